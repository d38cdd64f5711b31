//! The results page's held-out section says what `results/heldout/*.json`
//! holds: each family's line is re-derived here from the per-day rows with
//! an independent computation of the mean, the 95% interval, the share of
//! days at or above passive and the worst day.

use std::path::Path;

use serde_json::Value;

/// Student's t 0.975 quantile, as the page uses it (to 30 by table, then
/// 2.00 / 1.98 / 1.96).
fn t975(df: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    match df {
        0 => 0.0,
        d if d <= 30 => T[d - 1],
        d if d <= 60 => 2.00,
        d if d <= 120 => 1.98,
        _ => 1.96,
    }
}

/// "mean% ± half" of ratios, two decimals.
fn pct(r: &[f64]) -> String {
    let n = r.len() as f64;
    let mean = r.iter().sum::<f64>() / n;
    let var = r.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    let half = t975(r.len() - 1) * (var / n).sqrt();
    format!("{:.2}% ± {:.2}", 100.0 * mean, 100.0 * half)
}

#[test]
fn every_held_out_line_of_the_page_is_its_json_rederived() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let page = std::fs::read_to_string(root.join("results/README.md")).unwrap();
    let dir = root.join("results/heldout");
    let mut families = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let v: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let name = v["scenario"].as_str().unwrap();
        let rows = v["rows"].as_array().unwrap();
        assert!(rows.len() >= 2, "{name}");
        for (k, label) in [(0, "plain"), (1, "guarded")] {
            let ratio =
                |r: &Value, of: &str| r["scores"][k].as_f64().unwrap() / r[of].as_f64().unwrap();
            let vs_p: Vec<f64> = rows.iter().map(|r| ratio(r, "passive")).collect();
            let vs_q: Vec<f64> = rows.iter().map(|r| ratio(r, "planner")).collect();
            let share =
                vs_p.iter().filter(|&&x| x >= 1.0 - 1e-12).count() as f64 / vs_p.len() as f64;
            let (worst_at, worst) = vs_p
                .iter()
                .copied()
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            let line = format!(
                "| {name} | {label} | {} | {} | {:.0}% | {:.2}% ({}) |",
                pct(&vs_p),
                pct(&vs_q),
                100.0 * share,
                100.0 * worst,
                rows[worst_at]["draw"]
            );
            assert!(page.contains(&line), "the page lacks\n{line}");
        }
        // Every day is a held-out one.
        assert!(
            rows.iter()
                .all(|r| r["draw"].as_u64().unwrap() >= uavreg::heldout::HELD_OUT_FIRST),
            "{name}"
        );
        families += 1;
    }
    assert!(families >= 1, "no results/heldout/*.json");
}

/// Mean and 95% half-width of `v` (Student's t over its values).
fn mean_half(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (mean, 0.0);
    }
    let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    (mean, t975(v.len() - 1) * (var / n).sqrt())
}

#[test]
fn every_ablation_line_of_the_page_is_its_json_rederived() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let page = std::fs::read_to_string(root.join("results/README.md")).unwrap();
    let dir = root.join("results/heldout-ablation");
    let jsons: Vec<_> = std::fs::read_dir(&dir)
        .map(|d| {
            d.map(|e| e.unwrap().path())
                .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("json"))
                .collect()
        })
        .unwrap_or_default();
    if jsons.is_empty() {
        // Not run yet: the page has no such section either.
        assert!(!page.contains("## Held-out ablation"));
        return;
    }
    let mut lines = 0;
    for path in jsons {
        let v: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let name = v["scenario"].as_str().unwrap();
        let rows = v["rows"].as_array().unwrap();
        let controllers: Vec<&str> = v["controllers"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_str().unwrap())
            .collect();
        // policy:DIR/VARIANT-sSEED.toml; the RL stage's actor is
        // rl_search-sSEED-rl.toml.
        let variant = |c: &str| -> Option<String> {
            let stem = Path::new(c.strip_prefix("policy:")?)
                .file_stem()?
                .to_str()?
                .to_string();
            if stem.ends_with("-rl") {
                return Some("rl".into());
            }
            Some(stem.rsplit_once("-s")?.0.to_string())
        };
        for v in ["clone", "rl", "rl_search", "search", "blind"] {
            let ks: Vec<usize> = (0..controllers.len() - 2)
                .filter(|&k| variant(controllers[k]).as_deref() == Some(v))
                .collect();
            if ks.is_empty() {
                continue;
            }
            let per_seed = |of: &str| -> Vec<Vec<f64>> {
                ks.iter()
                    .map(|&k| {
                        rows.iter()
                            .map(|r| r["scores"][k].as_f64().unwrap() / r[of].as_f64().unwrap())
                            .collect()
                    })
                    .collect()
            };
            let mean = |x: &Vec<f64>| x.iter().sum::<f64>() / x.len() as f64;
            let (p, q) = (per_seed("passive"), per_seed("planner"));
            let (pm, ph) = mean_half(&p.iter().map(mean).collect::<Vec<_>>());
            let (qm, qh) = mean_half(&q.iter().map(mean).collect::<Vec<_>>());
            let share = p
                .iter()
                .map(|x| x.iter().filter(|&&r| r >= 1.0 - 1e-12).count() as f64 / x.len() as f64)
                .sum::<f64>()
                / p.len() as f64;
            let worst = p.iter().flatten().copied().fold(f64::INFINITY, f64::min);
            let line = format!(
                "| {name} | {v} | {} | {} | {:.2}% ± {:.2} | {:.2}% ± {:.2} | {:.0}% | {:.2}% |",
                ks.len(),
                rows.len(),
                100.0 * pm,
                100.0 * ph,
                100.0 * qm,
                100.0 * qh,
                100.0 * share,
                100.0 * worst
            );
            assert!(page.contains(&line), "the page lacks\n{line}");
            lines += 1;
        }
        assert!(
            rows.iter()
                .all(|r| r["draw"].as_u64().unwrap() >= uavreg::heldout::HELD_OUT_FIRST),
            "{name}"
        );
    }
    assert!(lines >= 1, "no ablation line re-derived");
}
