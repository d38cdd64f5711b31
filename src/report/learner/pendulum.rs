//! The learner checked against a peer: our DDPG and TD3 beside CleanRL's
//! on Gymnasium's Pendulum-v1.

use super::*;

/// Episodes whose returns make a Pendulum run's final return.
const LAST: usize = 10;

/// A Pendulum run's returns, episode by episode.
fn returns(path: &Path) -> Vec<f64> {
    read_csv(path)
        .unwrap_or_default()
        .iter()
        .filter_map(|r| r.get(1)?.parse().ok())
        .collect()
}

/// The Pendulum check: the table and one figure per algorithm.
pub(super) fn pendulum(w: &mut String, out: &Path, fig: &Path) -> Result<(), ReportError> {
    let dir = out.join("pendulum");
    if runs(&dir, "ours-td3", ".csv").is_empty() {
        return Ok(());
    }
    let _ = writeln!(
        w,
        "### Checked against a peer: Pendulum-v1\n\nBefore asking whether the paper's recipe learns our task, we check that our learner learns one that is not ours. `learn::pendulum` is Gymnasium's Pendulum-v1, equal to PyPI gymnasium 1.2.3's to the bit over whole episodes of random torques (`tests/pendulum.rs`). `uavreg pendulum` trains our DDPG or TD3 (tch) on it stepped as CleanRL's `ddpg_continuous_action.py` and `td3_continuous_action.py` step it, with CleanRL's hyper-parameters (256-256, Adam 3e-4, batch 256, τ = 0.005, γ = 0.99, exploration sd 0.1 of the torque range, TD3 smoothing 0.2 clipped to 0.5, delay 2); `bringup/peers/cleanrl-pendulum.sh` runs CleanRL's own files (`vendor/cleanrl`, unmodified) with the same steps on the same machine and the same torch. *final return* is the mean return of a run's last {LAST} training episodes; *within CleanRL's band* means our mean over the seeds lies within one standard deviation of CleanRL's. The differences that remain are listed in `src/learn/pendulum_run.rs`.\n\n| algorithm | implementation | seeds | steps | final return (mean ± sd) | within CleanRL's band |\n|---|---|---|---|---|---|"
    );
    let mut figures = Vec::new();
    for algo in ["ddpg", "td3"] {
        let mut finals = Vec::new();
        let mut curves = Vec::new();
        for who in ["ours", "cleanrl"] {
            let (f, curve, steps) = pendulum_runs(&dir, who, algo);
            curves.push(curve);
            finals.push((who, f, steps));
        }
        let (cm, csd) = mean_sd(&finals[1].1);
        for (who, f, steps) in &finals {
            if f.is_empty() {
                continue;
            }
            let (m, sd) = mean_sd(f);
            let verdict = if *who == "ours" && !finals[1].1.is_empty() {
                if (m - cm).abs() <= csd {
                    format!("yes ({:+.1} from CleanRL's mean)", m - cm)
                } else {
                    format!("**no** ({:+.1} from CleanRL's mean, sd {csd:.1})", m - cm)
                }
            } else {
                "—".into()
            };
            let _ = writeln!(
                w,
                "| {} | {who} | {} | {steps} | {m:.1} ± {sd:.1} | {verdict} |",
                algo.to_uppercase(),
                f.len()
            );
        }
        let name = format!("pendulum-{algo}.svg");
        plot::lines(
            &fig.join(&name),
            &format!(
                "Pendulum-v1, {}: episode return (mean; band: lowest to highest seed)",
                algo.to_uppercase()
            ),
            "environment step",
            "episode return",
            &curves,
        )?;
        figures.push(format!("![Pendulum {algo}](fig/{name})"));
    }
    let _ = writeln!(w, "\n{}\n", figures.join("\n\n"));
    Ok(())
}

/// One implementation's (`who`) Pendulum runs of `algo`: each run's final
/// return, their curves as a band, and the steps of a run.
fn pendulum_runs(dir: &Path, who: &str, algo: &str) -> (Vec<f64>, Series, usize) {
    let rs: Vec<Vec<f64>> = runs(dir, &format!("{who}-{algo}"), ".csv")
        .iter()
        .map(|(_, p)| returns(p))
        .filter(|r| !r.is_empty())
        .collect();
    let f: Vec<f64> = rs
        .iter()
        .map(|r| {
            let t = &r[r.len().saturating_sub(LAST)..];
            t.iter().sum::<f64>() / t.len() as f64
        })
        .collect();
    let curve = banded(
        if who == "ours" {
            "ours (tch)"
        } else {
            "CleanRL"
        },
        &rs.iter()
            .map(|r| {
                r.iter()
                    .enumerate()
                    .map(|(k, &y)| (200.0 * (k + 1) as f64, y))
                    .collect()
            })
            .collect::<Vec<_>>(),
        Band::Range,
    );
    let steps = rs.first().map_or(0, |r| 200 * r.len());
    (f, curve, steps)
}
