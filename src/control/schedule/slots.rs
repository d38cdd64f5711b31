//! Which UAVs of the fleet fill a stage's slots: by name, one to one, or by
//! docs/model.md's rule (the joiner, the quitter, then the nearest).

use super::*;

impl Runner {
    /// The fleet indices filling `stage`'s slots for the fleet `members`.
    pub fn fill(&self, stage: &Stage, members: &[Member]) -> Result<Vec<usize>, SlotError> {
        if let Rule::Identity = self.rule {
            return if members.len() == stage.len() {
                Ok((0..stage.len()).collect())
            } else {
                Err(SlotError(format!(
                    "{} drives {} UAVs but the fleet has {}",
                    stage.label(),
                    stage.len(),
                    members.len()
                )))
            };
        }
        if let Some(names) = &stage.slots {
            return names
                .iter()
                .map(|n| {
                    self.names
                        .iter()
                        .position(|m| m == n)
                        .ok_or_else(|| SlotError(format!("unknown UAV `{n}`")))
                })
                .collect();
        }
        fill_by_rule(stage, members).ok_or_else(|| {
            let count = |s: Status| members.iter().filter(|m| m.status == s).count();
            SlotError(format!(
                "{} drives {} UAVs{}, but the fleet has {} serving, {} ascending and {} waiting",
                stage.label(),
                stage.len(),
                if stage.joiner.is_some() {
                    " (one of them joining)"
                } else {
                    ""
                },
                count(Status::Serving),
                count(Status::Ascending),
                count(Status::Waiting)
            ))
        })
    }
}

/// docs/model.md's rule; `None` when the fleet cannot fill the slots.
fn fill_by_rule(stage: &Stage, members: &[Member]) -> Option<Vec<usize>> {
    let mut slots: Vec<Option<usize>> = vec![None; stage.len()];
    let mut free: Vec<usize> = members
        .iter()
        .enumerate()
        .filter(|(_, m)| m.status.is_flying())
        .map(|(i, _)| i)
        .collect();
    if let Some(j) = stage.joiner {
        let climbing = free
            .iter()
            .copied()
            .find(|&i| members[i].status == Status::Ascending);
        let joiner =
            climbing.or_else(|| members.iter().position(|m| m.status == Status::Waiting))?;
        free.retain(|&i| i != joiner);
        slots[j] = Some(joiner);
    }
    if let Some(q) = stage.quitter {
        let low = free
            .iter()
            .copied()
            .filter(|&i| members[i].status == Status::Serving)
            .min_by(|&a, &b| members[a].energy.total_cmp(&members[b].energy))?;
        free.retain(|&i| i != low);
        slots[q] = Some(low);
    }
    let open: Vec<usize> = (0..stage.len()).filter(|&s| slots[s].is_none()).collect();
    if open.len() != free.len() {
        return None;
    }
    let from: Vec<Point> = free.iter().map(|&i| members[i].pos).collect();
    let targets: Vec<Point> = open.iter().map(|&s| stage.starts[s]).collect();
    for (u, t) in assign(&from, &targets).into_iter().enumerate() {
        slots[open[t]] = Some(free[u]);
    }
    slots.into_iter().collect()
}
