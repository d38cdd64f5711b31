//! The command a sidecar gives to reproduce a `train` run: every flag
//! given, each `--set` as one shell word.

use super::*;

/// The command that reproduces this run, for the sidecar: the flags given,
/// the seed, and every `--set` in order.
pub(super) fn command_line(a: &Args, cfg: &TrainConfig) -> Result<String> {
    let mut command = format!(
        "uavreg train --scenario {} --out {}",
        a.scenario()?.display(),
        a.out()?.display(),
    );
    for (flag, given) in [
        ("--draw", (a.draw != 0).then(|| a.draw.to_string())),
        ("--algorithm", a.algorithm.clone()),
        ("--workers", a.workers.map(|w| w.to_string())),
        ("--episodes", a.episodes.map(|e| e.to_string())),
    ] {
        if let Some(v) = given {
            command += &format!(" {flag} {v}");
        }
    }
    command += &format!(" --seed {}", cfg.seed);
    if a.paper {
        command += " --paper";
    }
    for s in &a.sets {
        command += &format!(" --set {}", shell_word(s));
    }
    Ok(command)
}

/// `s` as one shell word: as it is when it holds only characters a shell
/// leaves alone, otherwise in single quotes (a `'` inside written `'\''`),
/// so that the sidecar's command runs as given.
fn shell_word(s: &str) -> String {
    let plain = s
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || "-_=.,:/+@%".contains(c));
    if plain {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

#[cfg(test)]
mod tests {
    use super::shell_word;

    #[test]
    fn sidecar_words_survive_a_shell() {
        assert_eq!(shell_word("bc_l2=0"), "bc_l2=0");
        assert_eq!(shell_word("hidden=[400, 300]"), "'hidden=[400, 300]'");
        assert_eq!(
            shell_word("teachers=[\"passive\"]"),
            "'teachers=[\"passive\"]'"
        );
        assert_eq!(shell_word("a'b"), "'a'\\''b'");
    }
}
