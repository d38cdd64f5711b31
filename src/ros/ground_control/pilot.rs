//! Loading what drives the fleet: the policy or the schedule, checked
//! against the fleet's names, and the node's declared parameters.

use super::*;

/// Loads the policy and checks it against the fleet: the one-line reason
/// when it does not parse or does not fit (stop at start-up).
pub fn load_decider(opts: &GroundControlOptions) -> Result<Decider, RosError> {
    let file = match &opts.pilot {
        Pilot::Schedule(file) => return load_schedule(opts, file),
        Pilot::Policy(file) => file,
    };
    let policy = Policy::load(file)?;
    let n = policy.meta.scenario.uavs;
    let names = opts.uavs.clone().unwrap_or_else(|| default_names(n));
    check_names(&names, &opts.identity.namespace)?;
    let p = Params::default();
    let config = decider_config(opts, names);
    if policy.meta.action.d_max > p.d_max + 1e-12 {
        return Err(crate::policy::PolicyError::new(
            file.display(),
            format!(
                "the policy moves up to {} units per epoch, more than d_max = {}",
                policy.meta.action.d_max, p.d_max
            ),
        )
        .into());
    }
    Decider::new(config, PolicyController::new(policy))
}

/// The decider's configuration from the node's options, for the UAVs
/// `names`: the one place both pilots get it from.
pub(super) fn decider_config(opts: &GroundControlOptions, names: Vec<String>) -> DeciderConfig {
    DeciderConfig {
        epoch_period: opts.epoch_period,
        battery_capacity: opts.battery_capacity,
        stale_after: opts.stale_after.max(1),
        epoch_origin: opts.epoch_origin,
        guard: opts.guard,
        ..DeciderConfig::defaults(names)
    }
}

/// Refuses a UAV named twice in `uavs`, after resolving each name in the
/// node's namespace (`uav1` and `/uav1` are the same UAV at the root: their
/// topics are the same), or a name that is not a valid topic name.
pub(super) fn check_names(names: &[String], namespace: &str) -> Result<(), RosError> {
    let mut seen: Vec<(String, &str)> = Vec::with_capacity(names.len());
    for n in names {
        let full = crate::ros::rcl::topics::resolve(namespace, n)
            .map_err(|e| crate::ros::ArgsError::new("uavs", format!("uavs: {e}")))?
            .to_string();
        if let Some((_, first)) = seen.iter().find(|(f, _)| *f == full) {
            let what = if *first == n.as_str() {
                format!("uavs: `{n}` is named twice")
            } else {
                format!("uavs: `{first}` and `{n}` are the same UAV ({full})")
            };
            return Err(crate::ros::ArgsError::new("uavs", what).into());
        }
        seen.push((full, n));
    }
    Ok(())
}

/// The schedule in `file`, checked against the fleet of the scenario it
/// serves (its UAVs, or `uavs`).
pub(super) fn load_schedule(opts: &GroundControlOptions, file: &Path) -> Result<Decider, RosError> {
    let schedule = Schedule::load(file).map_err(|e| RosError::Setup(e.to_string()))?;
    let scenario = Scenario::load(&schedule.scenario)?;
    let n = scenario.config.uavs.len();
    let names = opts.uavs.clone().unwrap_or_else(|| default_names(n));
    check_names(&names, &opts.identity.namespace)?;
    if names.len() != n {
        return Err(RosError::Setup(format!(
            "{}: the schedule's fleet ({}) has {n} UAVs but `uavs` names {}",
            file.display(),
            schedule.scenario.display(),
            names.len()
        )));
    }
    schedule
        .check(&scenario.config, &names)
        .map_err(|e| RosError::Setup(e.to_string()))?;
    Decider::scheduled(decider_config(opts, names), &schedule)
}

/// What drives the fleet, for logs: the policy or the schedule file.
pub(super) fn pilot_name(opts: &GroundControlOptions) -> String {
    opts.pilot.path().display().to_string()
}

/// The node's parameters as declared at start-up.
pub(super) fn declared(opts: &GroundControlOptions, names: &[String]) -> Vec<Parameter> {
    let shown = |p: &Path| p.display().to_string();
    let (policy, schedule) = match &opts.pilot {
        Pilot::Policy(f) => (shown(f), String::new()),
        Pilot::Schedule(f) => (String::new(), shown(f)),
    };
    let p = |name: &str, value: ParameterValue| Parameter {
        name: name.into(),
        value,
    };
    vec![
        // The pilot not chosen is declared empty, as its default is.
        p(gc::POLICY.name(), policy.to_parameter()),
        p(gc::SCHEDULE.name(), schedule.to_parameter()),
        p(gc::UAVS.name(), names.to_vec().to_parameter()),
        p(gc::EPOCH_PERIOD.name(), opts.epoch_period.to_parameter()),
        p(gc::USE_SIM_TIME.name(), opts.use_sim_time.to_parameter()),
        p(
            gc::BATTERY_CAPACITY.name(),
            opts.battery_capacity.to_parameter(),
        ),
        p(
            gc::DECISION_TIMEOUT.name(),
            opts.decision_timeout.to_parameter(),
        ),
        p(gc::STALE_AFTER.name(), opts.stale_after.to_parameter()),
        p(gc::FRAME_ID.name(), opts.frame_id.clone().to_parameter()),
        p(
            gc::EPOCH_ORIGIN.name(),
            ParameterValue::Integer(opts.epoch_origin.map_or(-1, i64::from)),
        ),
        p(gc::GUARD.name(), opts.guard.is_some().to_parameter()),
        p(
            gc::GUARD_MARGIN.name(),
            opts.guard.unwrap_or_default().margin.to_parameter(),
        ),
        p(
            gc::GUARD_EPOCHS.name(),
            opts.guard.unwrap_or_default().epochs.to_parameter(),
        ),
        p(gc::AUTOSTART.name(), opts.autostart.to_parameter()),
        p(gc::FLEET.name(), opts.fleet.clone().to_parameter()),
    ]
}

#[cfg(test)]
mod tests {
    use super::check_names;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn a_uav_named_twice_is_refused_after_resolving() {
        assert!(check_names(&names(&["uav1", "uav2"]), "/").is_ok());
        let e = check_names(&names(&["uav1", "uav2", "/uav1"]), "/").unwrap_err();
        assert!(e.to_string().contains("same UAV"), "{e}");
        assert!(check_names(&names(&["uav1", "uav1"]), "/").is_err());
        // In a namespace, `/uav1` is another UAV than `uav1` (= /team/uav1).
        assert!(check_names(&names(&["uav1", "/uav1"]), "/team").is_ok());
        assert!(check_names(&names(&["uav1", "/team/uav1"]), "/team").is_err());
        assert!(check_names(&names(&["bad name"]), "/").is_err());
    }
}
