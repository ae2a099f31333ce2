//! Putting vehicles in a world by hand: [`World::place`] and the checks of a
//! hand-placed state ([`PlacementError`]), and the stop queue's order.

use super::*;

/// Why a hand-placed start is unusable.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlacementError {
    /// More than six other vehicles.
    #[error("{count} other vehicles given, at most {MAX_OTHERS} fit")]
    TooMany {
        /// How many were given.
        count: usize,
    },
    /// A state has a NaN or infinite component, or a negative speed.
    #[error("{who}: state {field} = {value} is not a finite value in range")]
    BadState {
        /// `ego` or `other i` (0-based).
        who: String,
        /// The offending field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// An other vehicle's centre is not on its road's width.
    #[error("{who}: its centre is off the {route:?} road's lanes")]
    OffRoad {
        /// `other i` (0-based).
        who: String,
        /// Its road.
        route: Route,
    },
    /// [`World::set_queue_order`] got ids that are not the queued ones, or the world
    /// has already stepped.
    #[error(
        "queue order {given:?} is not a permutation of the queued vehicles {queued:?} at step 0"
    )]
    QueueOrder {
        /// The ids given.
        given: Vec<u32>,
        /// The ids queued.
        queued: Vec<u32>,
    },
    /// Two bodies overlap at the start.
    #[error("{a} and {b} overlap at the start")]
    Overlap {
        /// The first vehicle.
        a: String,
        /// The second vehicle.
        b: String,
    },
}

impl World {
    /// Starts an episode from a hand-placed state: the ego's `ego` state (any finite
    /// state with v ≥ 0; |ψ| is clamped to its bound) and up to six `others`, whose
    /// ids are 1, 2, ... in the given order. The world's generator is seeded with
    /// `seed` (for the drivers' draws and the arrivals). The target lane is the ego's lane (the right
    /// one if off the road). Errors on a non-finite or negative-speed state, an other
    /// vehicle off its road, or two overlapping bodies.
    ///
    /// Vehicles stopped in their stop region join the queue at step 0, ordered by id
    /// (the ego first); [`World::set_queue_order`] changes that order. A start outside
    /// the drivers' safe envelope (an other vehicle too fast to stop before its line or
    /// too close to the one ahead; see `drivers::safe_start_speed`) is accepted, but its
    /// driver then brakes as hard as it can and may not avoid a collision. An other
    /// vehicle placed past its intersection entry line counts as cleared to go; so
    /// does the ego: with its front past the entry line it counts as having entered
    /// the stop region, stopped there and entered the intersection (the latched APs).
    pub fn place(
        &mut self,
        ego: VehicleState,
        others: &[Placement],
        seed: u64,
    ) -> Result<Observation, PlacementError> {
        if others.len() > MAX_OTHERS {
            return Err(PlacementError::TooMany {
                count: others.len(),
            });
        }
        check_state("ego", &ego)?;
        let mut bodies = [Obb::of_vehicle(&ego, &self.scenario.vehicle); MAX_OTHERS + 1];
        for (i, p) in others.iter().enumerate() {
            let who = || format!("other {i}");
            check_state(&who(), &p.state)?;
            let (_, d) = Road::to_road(p.route, p.state.x, p.state.y);
            let mut s = p.state;
            s.theta = Road::heading(p.route);
            s.psi = 0.0;
            let body = Obb::of_vehicle(&s, &self.scenario.vehicle);
            let (_, dc) = Road::to_road(p.route, body.cx, body.cy);
            if self.road.lane_of(dc).is_none() || self.road.lane_of(d).is_none() {
                return Err(PlacementError::OffRoad {
                    who: who(),
                    route: p.route,
                });
            }
            bodies[i + 1] = body;
        }
        for a in 0..=others.len() {
            for b in a + 1..=others.len() {
                if bodies[a].overlaps(&bodies[b]) {
                    let name = |k: usize| {
                        if k == 0 {
                            "the ego".to_string()
                        } else {
                            format!("other {}", k - 1)
                        }
                    };
                    return Err(PlacementError::Overlap {
                        a: name(a),
                        b: name(b),
                    });
                }
            }
        }
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        self.seed = seed;
        let mut ego = ego;
        ego.psi = ego.psi.clamp(
            -self.scenario.vehicle.max_steering,
            self.scenario.vehicle.max_steering,
        );
        let body = Obb::of_vehicle(&ego, &self.scenario.vehicle);
        let lane = self.road.lane_of(body.cy).unwrap_or(Lane::Right);
        self.install(ego, others, lane, None);
        Ok(self.obs)
    }

    /// Sets up the episode from checked placements; `slow` overrides one vehicle's
    /// desired speed fraction (the sampled slow leader).
    pub(super) fn install(
        &mut self,
        ego: VehicleState,
        others: &[Placement],
        ego_lane: Lane,
        slow: Option<(usize, f64)>,
    ) {
        let scenario = Arc::clone(&self.scenario);
        self.step = 0;
        self.ego = ego;
        self.target_lane = ego_lane;
        self.last_action = Action {
            acc: 0.0,
            psi_dot: 0.0,
        };
        // An ego whose front is already past the intersection's entry line came
        // through the all-way stop the way the rules ask: it entered the stop region,
        // stopped there and entered the intersection. Without this a hand-placed start
        // beyond the intersection would carry latches no driven episode can have.
        let front = Obb::of_vehicle(&ego, &scenario.vehicle).front().0;
        let through = front > self.road.entry();
        self.latches = Latches {
            has_entered_stop_region: through,
            has_stopped_in_stop_region: through,
            has_entered_intersection: through,
        };
        self.queue.clear();
        self.outcome = None;
        self.n_others = others.len();
        for (i, p) in others.iter().enumerate() {
            let memory = DriverMemory::new(p.driver, &scenario, &mut self.rng);
            let mut vehicle = Vehicle::on_route(
                i as u32 + 1,
                p.route,
                Lane::Right,
                p.state,
                p.driver,
                memory,
            );
            let body = vehicle.body(&scenario.vehicle);
            let (_, d) = Road::to_road(p.route, body.cx, body.cy);
            vehicle.lane = self.road.lane_of(d).unwrap_or(Lane::Right);
            self.others[i] = vehicle;
            if let Some((_, fraction)) = slow.filter(|(k, _)| *k == i) {
                self.others[i].memory.speed_fraction = fraction;
            }
        }
        self.next_id = others.len() as u32 + 1;
        self.stats = InteractionStats::default();
        self.rules.reset();
        self.percept = Percept::new(&scenario, self.seed);
        self.refresh(&scenario);
        let set = self.rules.step(self.aps);
        self.outcome = self.decide_outcome(set.fired, set.terminate);
        self.update_stats();
        self.obs = observation::observe(self);
        self.perceive(true);
    }

    /// Reorders the stop queue of a freshly placed world (before its first
    /// step): `ids` must list exactly the queued vehicles (ego = 0), in the wanted
    /// priority order. Use it to start, e.g., with others queued ahead of a stopped ego
    /// (placement alone orders vehicles stopped at the start by id). The APs, the
    /// traffic rules' state 0 and the observation are recomputed.
    pub fn set_queue_order(&mut self, ids: &[u32]) -> Result<(), PlacementError> {
        let queued: Vec<u32> = self.queue.ids().collect();
        let mut sorted = ids.to_vec();
        sorted.sort_unstable();
        let mut expected = queued.clone();
        expected.sort_unstable();
        if self.step != 0 || sorted != expected {
            return Err(PlacementError::QueueOrder {
                given: ids.to_vec(),
                queued,
            });
        }
        self.queue.set_order(ids);
        let (bits, latches) = aps::evaluate(self);
        self.aps = bits;
        self.latches = latches;
        self.rules.reset();
        let set = self.rules.step(self.aps);
        self.outcome = self.decide_outcome(set.fired, set.terminate);
        self.obs = observation::observe(self);
        // at a hand-placed start the ego knows the order of those it perceives
        let perceived = self.percept.tracks;
        let seen: Vec<u32> = ids
            .iter()
            .copied()
            .filter(|&id| id == EGO_ID || perceived.as_slice().iter().any(|t| t.id == id))
            .collect();
        self.percept.queue.set_order(&seen);
        self.perceive(false);
        Ok(())
    }
}

fn check_state(who: &str, s: &VehicleState) -> Result<(), PlacementError> {
    for (field, value) in [
        ("x", s.x),
        ("y", s.y),
        ("theta", s.theta),
        ("v", s.v),
        ("psi", s.psi),
    ] {
        if !value.is_finite() || (field == "v" && value < 0.0) {
            return Err(PlacementError::BadState {
                who: who.to_string(),
                field,
                value,
            });
        }
    }
    Ok(())
}
