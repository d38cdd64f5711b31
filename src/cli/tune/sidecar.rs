//! `tune`'s policy sidecar: its shape and provenance before training, the
//! reproducing command, the `algorithm` it names and its figures on the
//! file as written.

use super::*;

/// The sidecar before training: shape, normalisation, provenance.
pub(super) fn sidecar(
    a: &Args,
    scenario: &crate::scenario::Scenario,
    name: &str,
    residual: Residual,
) -> Result<PolicyMeta> {
    let c = &scenario.config;
    let n = c.uavs.len();
    let bytes = std::fs::read(&scenario.path)
        .with_context(|| format!("{}: cannot read", scenario.path.display()))?;
    let mut hyper = toml::Table::new();
    hyper.insert("days".into(), (a.days as i64).into());
    hyper.insert("first_day".into(), (a.first_day as i64).into());
    hyper.insert("validation_days".into(), (a.validation_days as i64).into());
    hyper.insert("min_gain".into(), a.min_gain.into());
    hyper.insert("lead".into(), i64::from(a.lead).into());
    hyper.insert("scale".into(), a.scale.into());
    hyper.insert(
        "hidden".into(),
        toml::Value::Array(a.hidden.iter().map(|&h| (h as i64).into()).collect()),
    );
    hyper.insert("generations".into(), (a.generations as i64).into());
    hyper.insert("directions".into(), (a.directions as i64).into());
    hyper.insert("sigma".into(), a.sigma.into());
    hyper.insert("max_minutes".into(), a.max_minutes.into());
    hyper.insert("rl_episodes".into(), (a.rl_episodes as i64).into());
    if a.rl_episodes > 0 {
        hyper.insert("rl".into(), rl_table(a)?.into());
    }
    let mut meta = PolicyMeta {
        format: FORMAT.into(),
        name: name.into(),
        weights: Artifacts::named(name).weights_file(),
        scenario: ScenarioRef {
            name: scenario.name().into(),
            sha256: sha256_hex(&bytes),
            uavs: n,
            layout: c.layout,
            state_dim: 0,
            action_dim: 2 * n,
        },
        normalization: residual_normalization(scenario),
        action: ActionMeta {
            d_max: c.params.d_max,
            edge: EdgeRule::Shorten,
            decoding: ActionDecoding::Cartesian,
        },
        actor: ActorMeta {
            hidden: a.hidden.clone(),
        },
        training: TrainingMeta {
            command: command_line(a),
            algorithm: "residual+family-search".into(),
            seed: a.seed,
            workers: 1,
            commit: crate::cli::commit(),
            hyperparameters: hyper,
            ..Default::default()
        },
        evaluation: EvalMeta::default(),
        residual: Some(residual),
    };
    meta.scenario.state_dim = meta.state_dim();
    Ok(meta)
}

/// The policy's figures on the file as written (draw 0), beside passive's.
pub(super) fn evaluate(
    scenario: &crate::scenario::Scenario,
    meta: &PolicyMeta,
    weights: &crate::policy::ActorWeights,
) -> Result<EvalMeta> {
    let policy =
        policy_from(meta, weights).ok_or_else(|| anyhow!("the searched weights do not run"))?;
    let mut env = Env::new(scenario.config.clone());
    let p = &scenario.config.params;
    let ep = run_episode(&mut env, &mut PolicyController::new(policy));
    let passive = run_episode(&mut env, &mut Passive::default());
    let serving_end = passive.frames.last().map_or(0, |f| {
        f.iter().filter(|u| u.status == Status::Serving).count()
    });
    let optimum = static_optimum(
        &AccessModel::new(p),
        env.users(),
        serving_end,
        p.area_side,
        &SearchConfig::default(),
        None,
    )
    .served;
    let gain = transition_gain(
        &passive.served,
        &passive.changes,
        &ep.served,
        &ep.changes,
        p.beta,
    );
    Ok(EvalMeta {
        score: episode_score(&ep.served, p.beta, p.horizon),
        final_served: *ep.served.last().unwrap_or(&0),
        settled_served: settled_level(&ep.served),
        optimum,
        passive_score: episode_score(&passive.served, p.beta, p.horizon),
        gain: gain.map(|g| g.gain),
        window: gain.map(|g| [g.from, g.to]),
    })
}

/// The command that reproduces this run, every option written out.
fn command_line(a: &Args) -> String {
    let hidden: Vec<String> = a.hidden.iter().map(usize::to_string).collect();
    let rl: String = if a.rl_episodes > 0 {
        std::iter::once(format!(" --rl-episodes {}", a.rl_episodes))
            .chain(a.rl_set.iter().map(|s| format!(" --rl-set {s}")))
            .collect()
    } else {
        String::new()
    };
    format!(
        "uavreg tune --scenario {} --out {} --days {} --first-day {} --validation-days {} --min-gain {} --seed {} --lead {} --scale {} --hidden {} --generations {} --directions {} --sigma {} --max-minutes {}{rl}",
        a.scenario.display(),
        a.out.display(),
        a.days,
        a.first_day,
        a.validation_days,
        a.min_gain,
        a.seed,
        a.lead,
        a.scale,
        hidden.join(","),
        a.generations,
        a.directions,
        a.sigma,
        a.max_minutes
    )
}

/// The sidecar's `algorithm`: the stages run (`rl`: the RL stage's
/// config, if it ran), and whether validation kept what they trained.
pub(super) fn algorithm(
    rl: Option<&crate::learn::TrainConfig>,
    search: bool,
    kept: bool,
) -> String {
    let learner = rl.map(|c| {
        format!(
            "+family-{}-{}",
            if c.td3 { "td3" } else { "ddpg" },
            match c.algorithm {
                crate::learn::Algorithm::Apc => "apc",
                crate::learn::Algorithm::Ddpg => "plain",
            }
        )
    });
    let stages = format!(
        "residual{}{}",
        learner.as_deref().unwrap_or(""),
        if search || rl.is_none() {
            "+family-search"
        } else {
            ""
        }
    );
    if kept {
        stages
    } else {
        format!(
            "residual ({} not kept)",
            if rl.is_some() { "training" } else { "search" }
        )
    }
}
