//! `train`'s direct-search stage after the learner, with its log.

use super::*;

/// The direct-search stage: from the best trained actor, on the episode
/// score; writes OUT.search.csv (generation, episodes, elapsed_s, score).
pub(super) fn direct_search(
    a: &Args,
    scenario: &Scenario,
    cfg: &TrainConfig,
    start: &ActorWeights,
    trained_s: f64,
) -> Result<SearchOutcome> {
    let out = a.out()?;
    let path = Artifacts::at(out)
        .map(|f| f.search_log())
        .unwrap_or_else(|| out.with_file_name("policy.search.csv"));
    let mut log = std::io::BufWriter::new(
        std::fs::File::create(&path)
            .with_context(|| format!("{}: cannot create", path.display()))?,
    );
    writeln!(log, "generation,episodes,elapsed_s,score,generation_best")?;
    let bar = progress_bar(cfg.search_generations, "search generation");
    let mut log_error = None;
    let settings = SearchSettings {
        generations: cfg.search_generations,
        directions: cfg.search_directions,
        sigma: cfg.search_sigma,
        step: cfg.search_step,
        top: cfg.search_top,
        threads: cfg.search_threads,
        seed: cfg.seed,
        // Its own budget when given, otherwise what is left of the run's.
        max_seconds: if cfg.search_max_minutes > 0.0 {
            cfg.search_max_minutes * 60.0
        } else {
            (cfg.max_minutes * 60.0 - trained_s).max(1.0)
        },
    };
    let norm = Normalization::for_scenario(&scenario.config);
    let out = search(
        &scenario.config,
        &norm,
        &cfg.eval_space(&scenario.config),
        start,
        &settings,
        &STOP,
        &mut |g| {
            if let Err(e) = writeln!(
                log,
                "{},{},{:.3},{},{}",
                g.generation, g.episodes, g.elapsed_s, g.score, g.generation_best
            ) {
                log_error.get_or_insert(e);
            }
            bar.set_position(g.generation);
            bar.set_message(format!("SC {:.0}, {} episodes", g.score, g.episodes));
        },
    )?;
    bar.finish_and_clear();
    log.flush()?;
    if let Some(e) = log_error {
        return Err(anyhow!("{}: cannot write: {e}", path.display()));
    }
    Ok(out)
}
