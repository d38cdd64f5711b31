//! The held-out ablation of the family recipe: each stage's policy, per
//! seed, on the same held-out days, from `results/heldout-ablation/NAME.json`
//! (written by `bringup/heldout-ablation.sh`, i.e. one `uavreg eval --draws
//! --with … --json` per family). Per variant, each seed's mean ratio over
//! the days, then the mean over the seeds with a 95% interval (Student's t
//! over the seeds).

use std::fmt::Write as _;
use std::path::Path;

use super::heldout::HeldOut;
use crate::heldout::{Summary, mean_ci, summarise};

/// The variants in the order of the recipe, with what each is.
const VARIANTS: [(&str, &str); 5] = [
    (
        "clone",
        "the planner's clone: the untrained residual policy, its base",
    ),
    (
        "rl",
        "+ the RL stage: its trained actor (TD3 in the APC structure over the training days)",
    ),
    (
        "rl_search",
        "+ the direct search, from the trained actor where it beats the clone on the training days, else from the clone",
    ),
    ("search", "the direct search alone, from the clone"),
    (
        "blind",
        "the paper's blind state (the earlier recipe: clones, DAgger, a search on the file)",
    ),
];

/// The variant and seed a controller of the ablation names:
/// `policy:…/VARIANT-sSEED.toml`, the RL stage's pick being
/// `policy:…/rl_search-sSEED-rl.toml`.
pub fn variant_of(controller: &str) -> Option<(&'static str, u64)> {
    let file = controller.strip_prefix("policy:")?;
    let stem = Path::new(file).file_stem()?.to_str()?;
    let (stem, rl) = match stem.strip_suffix("-rl") {
        Some(s) => (s, true),
        None => (stem, false),
    };
    let (variant, seed) = stem.rsplit_once("-s")?;
    let seed = seed.parse().ok()?;
    let variant = if rl { "rl" } else { variant };
    VARIANTS
        .iter()
        .find(|(v, _)| *v == variant)
        .map(|(v, _)| (*v, seed))
}

/// One variant over its seeds: (seeds, mean / passive with its interval,
/// mean / planner:1 with its interval, share of days ≥ passive, worst day).
pub fn over_seeds(per_seed: &[(Summary, Summary)]) -> (usize, (f64, f64), (f64, f64), f64, f64) {
    let p: Vec<f64> = per_seed.iter().map(|s| s.0.mean).collect();
    let q: Vec<f64> = per_seed.iter().map(|s| s.1.mean).collect();
    let share = per_seed.iter().map(|s| s.0.at_least_one).sum::<f64>() / p.len().max(1) as f64;
    let worst = per_seed
        .iter()
        .map(|s| s.0.worst)
        .fold(f64::INFINITY, f64::min);
    (per_seed.len(), mean_ci(&p), mean_ci(&q), share, worst)
}

/// Writes the section (nothing when no family has been run).
pub fn section(w: &mut String, results: &Path, families: &[&str]) {
    let runs: Vec<(&str, HeldOut)> = families
        .iter()
        .filter_map(|f| {
            HeldOut::read_any(&results.join("heldout-ablation").join(format!("{f}.json")))
                .map(|h| (*f, h))
        })
        .collect();
    if runs.is_empty() {
        return;
    }
    let _ = writeln!(
        w,
        "## Held-out ablation of the family recipe\n\nEach stage of the family recipe on the same held-out days, its result taken as it is (no validation step), per seed (`bringup/heldout-ablation.sh`, `heldout-ablation/NAME.json`). Per variant: the mean over the seeds of each seed's mean ratio to passive and to planner:1 over the days, with a 95% interval over the seeds (Student's t), the share of days at or above passive, and the worst day of any seed. The variants:\n"
    );
    for (v, what) in VARIANTS {
        let _ = writeln!(w, "- *{v}*: {what}");
    }
    let _ = writeln!(
        w,
        "\n| family | variant | seeds | days | / passive (95%) | / planner:1 (95%) | days ≥ passive | worst / passive |\n|---|---|---|---|---|---|---|---|"
    );
    for (family, h) in &runs {
        let rows = h.draw_rows();
        for (v, _) in VARIANTS {
            let per_seed: Vec<(Summary, Summary)> = h
                .controllers
                .iter()
                .enumerate()
                .filter(|(_, c)| variant_of(c).is_some_and(|(cv, _)| cv == v))
                .map(|(k, _)| summarise(&rows, k))
                .collect();
            if per_seed.is_empty() {
                continue;
            }
            let (seeds, p, q, share, worst) = over_seeds(&per_seed);
            let _ = writeln!(
                w,
                "| {family} | {v} | {seeds} | {} | {:.2}% ± {:.2} | {:.2}% ± {:.2} | {:.0}% | {:.2}% |",
                h.draws,
                100.0 * p.0,
                100.0 * p.1,
                100.0 * q.0,
                100.0 * q.1,
                100.0 * share,
                100.0 * worst
            );
        }
    }
    let _ = writeln!(w);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controllers_name_their_variant_and_seed() {
        let at = "policy:target/heldout-ablation/quit-n5";
        assert_eq!(
            variant_of(&format!("{at}/rl_search-s2-rl.toml")),
            Some(("rl", 2))
        );
        assert_eq!(
            variant_of(&format!("{at}/rl_search-s3.toml")),
            Some(("rl_search", 3))
        );
        assert_eq!(
            variant_of(&format!("{at}/clone-s1.toml")),
            Some(("clone", 1))
        );
        assert_eq!(variant_of(&format!("{at}/other-s1.toml")), None);
        assert_eq!(variant_of("passive"), None);
    }

    #[test]
    fn seeds_give_a_t_interval() {
        let s = |m: f64, worst: f64| {
            let mut a = Summary::of(&[m]);
            a.worst = worst;
            (a, a)
        };
        let (n, p, _, _, worst) = over_seeds(&[s(1.0, 0.99), s(1.02, 0.97), s(1.01, 0.98)]);
        assert_eq!(n, 3);
        assert!((p.0 - 1.01).abs() < 1e-12);
        // sd 0.01, t(2) = 4.303: 4.303 · 0.01 / √3.
        assert!((p.1 - 4.303 * 0.01 / 3f64.sqrt()).abs() < 1e-9, "{}", p.1);
        assert_eq!(worst, 0.97);
    }
}
