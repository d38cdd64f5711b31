//! Test helper: a paper-recipe episode log as `uavreg train` writes it.

use std::fmt::Write as _;
use std::path::Path;

/// Writes a log of `n` episodes at `path` (its folders made): `k` updates
/// and `secs` seconds per episode, a greedy test every 10th scoring
/// `score(episode)`.
pub(super) fn write_log(path: &Path, n: u64, k: u64, secs: u64, score: impl Fn(u64) -> f64) {
    let mut s = String::from(
        "episode,worker,actor_version,steps,reward,smoothed,noise_variance,updates,elapsed_s,test_score\n",
    );
    for e in 1..=n {
        let test = if e % 10 == 0 {
            score(e).to_string()
        } else {
            String::new()
        };
        let _ = writeln!(s, "{e},0,0,100,1,1,0.6,{},{}.0,{test}", k * e, secs * e);
    }
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, s).unwrap();
}
