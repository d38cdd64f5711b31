//! The page's experiment tables, one row per (scenario, variant) over the
//! seeds run: the ablation and the network sizes.

use std::fmt::Write as _;
use std::path::Path;

use super::read_csv;

/// Mean and sample standard deviation.
pub(super) fn mean_sd(v: &[f64]) -> (f64, f64) {
    let k = v.len() as f64;
    let mean = v.iter().sum::<f64>() / k.max(1.0);
    let sd = if v.len() > 1 {
        (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (k - 1.0)).sqrt()
    } else {
        0.0
    };
    (mean, sd)
}

/// (scenario, variant) and its runs' (wall time, score).
type Group = ((String, String), Vec<(f64, f64)>);

/// Groups `(scenario, variant, seed, wall_s, score)` rows by the first two
/// fields, in order of appearance.
fn grouped(rows: &[Vec<String>]) -> Vec<Group> {
    let mut out: Vec<Group> = Vec::new();
    for r in rows.iter().filter(|r| r.len() >= 5) {
        let (Ok(wall), Ok(score)) = (r[3].parse::<f64>(), r[4].parse::<f64>()) else {
            continue;
        };
        let key = (r[0].clone(), r[1].clone());
        match out.iter_mut().find(|(k, _)| *k == key) {
            Some((_, v)) => v.push((wall, score)),
            None => out.push((key, vec![(wall, score)])),
        }
    }
    out
}

/// Section 4. The ablation, from `ablation.csv` (written by `bringup/ablation.sh`).
pub(super) fn ablation(w: &mut String, out: &Path) {
    experiment_table(
        w,
        &out.join("ablation.csv"),
        "## Ablation\n\nEach variant trained at the same wall-time budget per scenario (`bringup/ablation.sh`, `ablation.csv`); episode score of the greedy policy, mean ± standard deviation over the seeds run.",
        "variant",
    );
}

/// Section 5. Network sizes at equal wall time, from `network-size.csv`.
pub(super) fn network_size(w: &mut String, out: &Path) {
    experiment_table(
        w,
        &out.join("network-size.csv"),
        "## Network size\n\nThe shipped recipe with each hidden size at the same wall-time budget (`bringup/ablation.sh sizes`, `network-size.csv`); the paper's 400-300 stays as its row.",
        "hidden",
    );
}

/// A table of `(scenario, variant, seed, wall_s, score, passive_score)`
/// rows from `path` under `heading`: per (scenario, variant), the seeds
/// run, the mean wall time and the score's mean ± standard deviation, and
/// that mean over passive reaction's. Nothing when the file is absent.
fn experiment_table(w: &mut String, path: &Path, heading: &str, variant: &str) {
    let Some(rows) = read_csv(path) else {
        return;
    };
    let _ = writeln!(
        w,
        "{heading}\n\n| scenario | {variant} | seeds | wall time | episode score | / passive |\n|---|---|---|---|---|---|"
    );
    for ((scenario, name), v) in grouped(&rows) {
        let (m, sd) = mean_sd(&v.iter().map(|x| x.1).collect::<Vec<_>>());
        let wall = mean_sd(&v.iter().map(|x| x.0).collect::<Vec<_>>()).0;
        let passive = rows
            .iter()
            .find(|r| r.len() >= 6 && r[0] == scenario)
            .and_then(|r| r[5].parse::<f64>().ok());
        let _ = writeln!(
            w,
            "| {scenario} | {name} | {} | {wall:.0} s | {m:.0} ± {sd:.0} | {} |",
            v.len(),
            passive.map_or("—".into(), |p| format!("{:.1}%", 100.0 * m / p))
        );
    }
    let _ = writeln!(w);
}
