//! N cars stepped together, writing straight into caller-provided flat buffers, with rayon
//! across cars above a size threshold (on a dedicated thread pool) and next-step autoreset.
//!
//! Car `i` of a batch seeded `s` is bit-identical to a lone [`EnvCar`] seeded `s + i`, whatever
//! the batch size or the number of threads: each car only ever touches its own state and rows.
use std::borrow::Cow;
use std::sync::Arc;

use rayon::prelude::*;

use crate::control::ControllerConfig;
use crate::error::{Error, Result};
use crate::memory::{check_budget, try_with_capacity};
use crate::model::fault::Fault;
use crate::model::road::RoadSpec;
use crate::rl::env::{action_of, ActionMode, EnvCar, EnvCarSnapshot, EnvConfig, StepResult, INFO_DIM};
use crate::rl::fault_sampler::FaultSamplerConfig;
use crate::rl::policy::{self, ReferencePolicy};
use crate::rl::randomisation::DomainRandomisation;
use crate::snapshot::corrupt;
use serde::{Deserialize, Serialize};

/// Rough heap bytes of one car like `car` with its output rows (for the memory check of a
/// batch before it is built).
fn car_bytes(car: &EnvCar, obs_dim: usize) -> f64 {
    let snapshot = crate::snapshot::encode(&car.snapshot()).map_or(0, |b| b.len());
    // The snapshot holds every buffer once; the car also holds weights and coefficients.
    (std::mem::size_of::<EnvCar>() + 3 * snapshot + 4 * obs_dim + 8 * (INFO_DIM + 4)) as f64
}

/// Below this many cars a step runs on the calling thread.
pub const PARALLEL_THRESHOLD: usize = 32;
/// Smallest number of cars handed to one rayon task.
const MIN_CARS_PER_TASK: usize = 8;
/// Cars stepped in lock-step ([`EnvCar::step_autoreset_lanes`]); the last group of a batch
/// may be smaller and is stepped car by car.
pub const LANES: usize = 4;

/// Smallest batch that prefetches (a smaller one stays in the core's L2 from step to step,
/// where the hints only cost).
pub const PREFETCH_MIN_CARS: usize = 128;

/// How [`Batch::reset`] seeds the cars it resets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ResetSeeds<'a> {
    /// Every car draws its own next seed.
    Own,
    /// Car `i` gets `base + i` (Gymnasium's `reset(seed=base)` of a vector env).
    Consecutive(u64),
    /// Car `i` gets `seeds[i]`, or its own next seed where that is `None` (one entry per car).
    PerCar(&'a [Option<u64>]),
}

impl ResetSeeds<'_> {
    /// The seed car `i` resets with (`None`: its own next one).
    pub fn of_car(&self, i: usize) -> Option<u64> {
        match *self {
            ResetSeeds::Own => None,
            ResetSeeds::Consecutive(base) => Some(base.wrapping_add(i as u64)),
            ResetSeeds::PerCar(seeds) => seeds[i],
        }
    }
}

impl From<Option<u64>> for ResetSeeds<'_> {
    fn from(seed: Option<u64>) -> Self {
        seed.map_or(ResetSeeds::Own, ResetSeeds::Consecutive)
    }
}

/// Output rows of one step, `N` cars: `obs` N×D, `reward`, `terminated`, `truncated` N, `info`
/// N×[`INFO_DIM`].
#[derive(Debug)]
pub struct StepBuffers<'a> {
    /// Observations, row-major N×D.
    pub obs: &'a mut [f32],
    /// Rewards.
    pub reward: &'a mut [f64],
    /// Terminated flags.
    pub terminated: &'a mut [bool],
    /// Truncated flags.
    pub truncated: &'a mut [bool],
    /// Info values, row-major N×[`INFO_DIM`].
    pub info: &'a mut [f64],
}

/// A run of consecutive cars with their actions and output rows.
struct Part<'a> {
    cars: &'a mut [EnvCar],
    actions: &'a [f64],
    /// Values per car's action.
    ad: usize,
    out: StepBuffers<'a>,
    /// Whether to prefetch the cars ahead ([`PREFETCH_MIN_CARS`]).
    prefetch: bool,
}

impl<'a> Part<'a> {
    /// The first `k` cars and the rest (observations of length `d`).
    fn split(self, k: usize, d: usize) -> (Part<'a>, Part<'a>) {
        let StepBuffers { obs, reward, terminated, truncated, info } = self.out;
        let (cars, (a, o), (r, te), (tr, inf)) = (
            self.cars.split_at_mut(k),
            (self.actions.split_at(self.ad * k), obs.split_at_mut(d * k)),
            (reward.split_at_mut(k), terminated.split_at_mut(k)),
            (truncated.split_at_mut(k), info.split_at_mut(INFO_DIM * k)),
        );
        let left = StepBuffers { obs: o.0, reward: r.0, terminated: te.0, truncated: tr.0, info: inf.0 };
        let right = StepBuffers { obs: o.1, reward: r.1, terminated: te.1, truncated: tr.1, info: inf.1 };
        let (ad, prefetch) = (self.ad, self.prefetch);
        (
            Part { cars: cars.0, actions: a.0, ad, out: left, prefetch },
            Part { cars: cars.1, actions: a.1, ad, out: right, prefetch },
        )
    }

    /// Step the cars on the calling thread, in groups of [`LANES`], each group's memory
    /// prefetched while the group before it steps.
    fn step_serial(self, d: usize) {
        let StepBuffers { obs, reward, terminated, truncated, info } = self.out;
        let ad = self.ad;
        let mut cars = self.cars;
        let reach = if self.prefetch { LANES } else { 0 };
        let first = reach.min(cars.len());
        EnvCar::prefetch_cars(&cars[..first], 0..first * EnvCar::PREFETCH_PIECES);
        for ((((a, o), inf), r), (te, tr)) in self
            .actions
            .chunks(ad * LANES)
            .zip(obs.chunks_mut(d * LANES))
            .zip(info.chunks_mut(INFO_DIM * LANES))
            .zip(reward.chunks_mut(LANES))
            .zip(terminated.chunks_mut(LANES).zip(truncated.chunks_mut(LANES)))
        {
            let k = LANES.min(cars.len());
            let (group, rest) = std::mem::take(&mut cars).split_at_mut(k);
            step_group(group, &rest[..reach.min(rest.len())], a, ad, o, inf, r, te, tr, d);
            cars = rest;
        }
    }

    /// Step the cars over the pool (inside it): rayon tasks of [`MIN_CARS_PER_TASK`] cars, each
    /// stepped as [`Part::step_serial`] does.
    fn step_stealing(self, d: usize) {
        let StepBuffers { obs, reward, terminated, truncated, info } = self.out;
        let (ad, prefetch) = (self.ad, self.prefetch);
        const TASK: usize = MIN_CARS_PER_TASK;
        self.cars
            .par_chunks_mut(TASK)
            .zip(self.actions.par_chunks(ad * TASK))
            .zip(obs.par_chunks_mut(d * TASK))
            .zip(info.par_chunks_mut(INFO_DIM * TASK))
            .zip(
                reward
                    .par_chunks_mut(TASK)
                    .zip(terminated.par_chunks_mut(TASK))
                    .zip(truncated.par_chunks_mut(TASK)),
            )
            .for_each(|((((cars, actions), obs), info), ((reward, terminated), truncated))| {
                let out = StepBuffers { obs, reward, terminated, truncated, info };
                Part { cars, actions, ad, out, prefetch }.step_serial(d)
            });
    }

    /// Step the cars on the pool threads `lo..hi` (inside the pool), an equal share of whole
    /// groups each: the calling thread keeps the half of the range its own index is in and
    /// leaves the other half to be stolen, so that with two threads each thread starts on the
    /// same cars at every step and their state stays in its core's cache (with work stealing
    /// alone the cars moved between the cores from step to step). Inside a share the tasks are
    /// small, so a thread that is done early takes over the rest of the other's.
    fn step_threads(self, lo: usize, hi: usize, d: usize) {
        if hi - lo <= 1 || self.cars.len() <= LANES {
            return self.step_stealing(d);
        }
        let mid = lo + (hi - lo) / 2;
        let groups = self.cars.len().div_ceil(LANES);
        let k = (groups * (mid - lo) / (hi - lo) * LANES).min(self.cars.len());
        let (left, right) = self.split(k, d);
        let me = rayon::current_thread_index().unwrap_or(lo);
        if (mid..hi).contains(&me) {
            rayon::join(|| right.step_threads(mid, hi, d), || left.step_threads(lo, mid, d));
        } else {
            rayon::join(|| left.step_threads(lo, mid, d), || right.step_threads(mid, hi, d));
        }
    }
}

/// Step one group of at most [`LANES`] cars (lock-step when full, prefetching the cars
/// `ahead`) and write their rows (observations of length `d`).
#[allow(clippy::too_many_arguments)]
#[inline]
fn step_group(
    cars: &mut [EnvCar],
    ahead: &[EnvCar],
    a: &[f64],
    ad: usize,
    o: &mut [f32],
    inf: &mut [f64],
    r: &mut [f64],
    te: &mut [bool],
    tr: &mut [bool],
    d: usize,
) {
    let mut res = [StepResult::default(); LANES];
    if let Ok(full) = <&mut [EnvCar; LANES]>::try_from(&mut *cars) {
        let actions = std::array::from_fn(|l| action_of(&a[ad * l..ad * (l + 1)]));
        res = EnvCar::step_autoreset_lanes(full, actions, ahead);
    } else {
        for (l, car) in cars.iter_mut().enumerate() {
            res[l] = car.step_autoreset(&a[ad * l..ad * (l + 1)]);
        }
    }
    for (l, car) in cars.iter().enumerate() {
        car.observe(&mut o[l * d..(l + 1) * d]);
        car.info(&mut inf[l * INFO_DIM..(l + 1) * INFO_DIM]);
        (r[l], te[l], tr[l]) = (res[l].reward, res[l].terminated, res[l].truncated);
    }
}

/// What a snapshot stores of a [`Batch`]: the configuration and every car (the thread pool and
/// what derives from the configuration are rebuilt).
#[derive(Debug, Serialize, Deserialize)]
pub struct BatchSnapshot<'a> {
    config: Cow<'a, EnvConfig>,
    num_threads: usize,
    autoreset: bool,
    cars: CarSnapshots<'a>,
}

/// The cars of a [`BatchSnapshot`]: a batch's own while it is written (each car's snapshot is
/// made as it is serialised, so no copy of them all is held), or those read back. Both have the
/// wire form of a sequence of [`EnvCarSnapshot`].
#[derive(Debug)]
enum CarSnapshots<'a> {
    Live(&'a [EnvCar]),
    Read(Vec<EnvCarSnapshot<'a>>),
}

impl Serialize for CarSnapshots<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            CarSnapshots::Live(cars) => s.collect_seq(cars.iter().map(EnvCar::snapshot)),
            CarSnapshots::Read(cars) => cars.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for CarSnapshots<'_> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        Vec::deserialize(d).map(CarSnapshots::Read)
    }
}

/// Cars of one vector environment.
pub struct Batch {
    cars: Vec<EnvCar>,
    obs_dim: usize,
    pool: Option<rayon::ThreadPool>,
    /// The thread count asked for (0 = one per core), kept for snapshots.
    num_threads: usize,
    /// Next-step autoreset (default) or none ([`Batch::set_autoreset`]).
    autoreset: bool,
}

impl std::fmt::Debug for Batch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Batch").field("cars", &self.cars.len()).field("obs_dim", &self.obs_dim).finish()
    }
}

fn check_len(field: &str, got: usize, want: usize) -> Result<()> {
    if got == want {
        Ok(())
    } else {
        Err(Error::range(field, got as f64, format!("length {want}")))
    }
}

impl Batch {
    /// `num_envs` cars of `cfg`, car `i` seeded `seed + i`, stepped on `num_threads` threads
    /// (0 = one per core; 1 = always on the calling thread).
    pub fn new(cfg: EnvConfig, num_envs: usize, num_threads: usize, seed: u64) -> Result<Self> {
        if num_envs == 0 {
            return Err(Error::range("num_envs", 0.0, ">= 1"));
        }
        cfg.validate()?;
        let obs_dim = cfg.obs_dim();
        let cfg = Arc::new(cfg);
        let first = EnvCar::new(cfg.clone(), seed)?;
        check_budget(
            "num_envs",
            num_envs as f64,
            num_envs as f64 * car_bytes(&first, obs_dim),
            "ask for fewer cars (or several envs in several processes)",
        )?;
        let mut cars = try_with_capacity("num_envs", num_envs)?;
        cars.push(first);
        for i in 1..num_envs {
            cars.push(cars[0].sibling(seed.wrapping_add(i as u64))?);
        }
        Batch::with_cars(cars, obs_dim, num_threads, true)
    }

    fn with_cars(cars: Vec<EnvCar>, obs_dim: usize, num_threads: usize, autoreset: bool) -> Result<Self> {
        let pool = if num_threads == 1 || cars.len() < PARALLEL_THRESHOLD {
            None
        } else {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(num_threads)
                .thread_name(|i| format!("halfcar-{i}"))
                .build()
                .map_err(|e| Error::invalid("num_threads", num_threads.to_string(), e.to_string()))?;
            Some(pool)
        };
        Ok(Batch { cars, obs_dim, pool, num_threads, autoreset })
    }

    /// The whole batch (configuration, every car's state, thread count, autoreset) for a
    /// snapshot.
    pub fn snapshot(&self) -> BatchSnapshot<'_> {
        BatchSnapshot {
            config: Cow::Borrowed(self.cars[0].config()),
            num_threads: self.num_threads,
            autoreset: self.autoreset,
            cars: CarSnapshots::Live(&self.cars),
        }
    }

    /// The batch of a [`Batch::snapshot`] (its configuration validated): it continues bit for
    /// bit like the batch that was saved.
    pub fn restore(s: BatchSnapshot<'_>) -> Result<Self> {
        s.config.validate().map_err(corrupt)?;
        let snapshots = match s.cars {
            CarSnapshots::Live(cars) => cars.iter().map(EnvCar::snapshot).collect(),
            CarSnapshots::Read(snapshots) => snapshots,
        };
        if snapshots.is_empty() {
            return Err(corrupt("a batch of no cars"));
        }
        let cfg = Arc::new(s.config.into_owned());
        let mut cars = try_with_capacity("snapshot cars", snapshots.len())?;
        for car in snapshots {
            cars.push(EnvCar::restore(cfg.clone(), car)?);
        }
        Batch::with_cars(cars, cfg.obs_dim(), s.num_threads.min(1024), s.autoreset)
    }

    /// With `true` (the default) a car whose episode ended is reset by the next step
    /// (next-step autoreset); with `false` steps refuse while any car's episode has ended
    /// (reset those cars with a masked [`Batch::reset`]).
    pub fn set_autoreset(&mut self, on: bool) {
        self.autoreset = on;
    }

    /// Whether steps autoreset ([`Batch::set_autoreset`]).
    pub fn autoreset(&self) -> bool {
        self.autoreset
    }

    /// Test hook: car `i`'s next step panics (inside the batch's worker threads for large
    /// batches), to test that the panic reaches the caller. Not for use outside tests.
    #[doc(hidden)]
    pub fn inject_panic(&mut self, i: usize) -> Result<()> {
        self.car_mut(i)?.inject_panic();
        Ok(())
    }

    /// Number of cars.
    pub fn len(&self) -> usize {
        self.cars.len()
    }

    /// Whether there are no cars (never: `new` refuses 0).
    pub fn is_empty(&self) -> bool {
        self.cars.is_empty()
    }

    /// Observation length D.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Threads a large step runs on (1 when stepped on the calling thread).
    pub fn threads(&self) -> usize {
        self.pool.as_ref().map_or(1, |p| p.current_num_threads())
    }

    /// The cars.
    pub fn cars(&self) -> &[EnvCar] {
        &self.cars
    }

    fn car_mut(&mut self, i: usize) -> Result<&mut EnvCar> {
        let n = self.cars.len();
        self.cars.get_mut(i).ok_or_else(|| Error::range("car index", i as f64, format!("[0, {n})")))
    }

    /// Car `i` drives on `road` from its next reset on.
    pub fn set_road(&mut self, i: usize, road: RoadSpec) -> Result<()> {
        self.car_mut(i)?.set_road(road)
    }

    /// Car `i` has faults `fault` from its next reset on.
    pub fn set_fault(&mut self, i: usize, fault: Fault) -> Result<()> {
        self.car_mut(i)?.set_fault(fault)
    }

    /// Every car draws its faults from `sampler` at each of its resets from now on (`None`:
    /// back to fixed faults). Each car draws from its own stream (its episode seed), so the
    /// faults of car `i` do not depend on N or the thread count. Episodes under way are kept.
    pub fn set_fault_sampler(&mut self, sampler: Option<FaultSamplerConfig>) -> Result<()> {
        if let Some(s) = &sampler {
            s.validate()?;
        }
        let shared = sampler.map(Arc::new);
        for car in &mut self.cars {
            car.set_fault_sampler(shared.clone())?;
        }
        Ok(())
    }

    /// Every car draws its parameters and road from `randomisation` at each of its resets from
    /// now on (`None`: off). Same per-car streams as [`Batch::set_fault_sampler`].
    pub fn set_randomisation(&mut self, randomisation: Option<DomainRandomisation>) -> Result<()> {
        if let Some(r) = &randomisation {
            r.validate()?;
        }
        let shared = randomisation.map(Arc::new);
        for car in &mut self.cars {
            car.set_randomisation(shared.clone())?;
        }
        Ok(())
    }

    /// Values per car's action ([`crate::rl::env::EnvConfig::action_dim`]).
    pub fn action_dim(&self) -> usize {
        self.cars[0].config().action_dim()
    }

    /// `Ok` when `actions` (N×[`Batch::action_dim`], row-major) are all finite; else an error
    /// naming the car.
    pub fn check_actions(&self, actions: &[f64]) -> Result<()> {
        let ad = self.action_dim();
        check_len("actions", actions.len(), ad * self.cars.len())?;
        match actions.iter().position(|v| !v.is_finite()) {
            None => Ok(()),
            Some(k) => Err(Error::range(
                format!("actions[{}][{}] (car {})", k / ad, k % ad, k / ad),
                actions[k],
                "a finite number (values are clipped to [-1, 1])",
            )),
        }
    }

    fn check_buffers(&self, out: &StepBuffers<'_>) -> Result<()> {
        let n = self.cars.len();
        check_len("obs buffer", out.obs.len(), n * self.obs_dim)?;
        check_len("reward buffer", out.reward.len(), n)?;
        check_len("terminated buffer", out.terminated.len(), n)?;
        check_len("truncated buffer", out.truncated.len(), n)?;
        check_len("info buffer", out.info.len(), n * INFO_DIM)
    }

    /// Reset the cars where `mask` is true (all when `None`), seeded as `seeds` says. Writes
    /// every car's observation and info; a wrong mask or seed length changes nothing.
    pub fn reset<'s>(
        &mut self,
        seeds: impl Into<ResetSeeds<'s>>,
        mask: Option<&[bool]>,
        obs: &mut [f32],
        info: &mut [f64],
    ) -> Result<()> {
        let seeds = seeds.into();
        let n = self.cars.len();
        if let Some(m) = mask {
            check_len("reset_mask", m.len(), n)?;
        }
        if let ResetSeeds::PerCar(s) = seeds {
            check_len("seed list", s.len(), n)?;
        }
        check_len("obs buffer", obs.len(), n * self.obs_dim)?;
        check_len("info buffer", info.len(), n * INFO_DIM)?;
        let d = self.obs_dim;
        for (i, car) in self.cars.iter_mut().enumerate() {
            if mask.is_none_or(|m| m[i]) {
                car.reset(seeds.of_car(i));
            }
            car.observe(&mut obs[i * d..(i + 1) * d]);
            car.info(&mut info[i * INFO_DIM..(i + 1) * INFO_DIM]);
        }
        Ok(())
    }

    /// One control period for every car under `actions` (N×[`Batch::action_dim`], row-major, checked with
    /// [`Batch::check_actions`] first: nothing moves on error). A car whose episode ended on the
    /// previous step is reset instead (next-step autoreset: action ignored, reward 0, flags false).
    pub fn step(&mut self, actions: &[f64], out: StepBuffers<'_>) -> Result<()> {
        self.step_interruptible(actions, out, usize::MAX, || false).map(|_| ())
    }

    /// [`Batch::step`] in slices of at most `chunk` cars, asking `interrupted` between two
    /// slices whether to stop. Returns `Ok(None)` when every car stepped, `Ok(Some(k))` when it
    /// stopped after the first `k` cars (the others did not move: the batch is then half
    /// stepped, which the caller must treat as broken). A batch of at most `chunk` cars is
    /// stepped exactly as [`Batch::step`] does, and slicing never changes any car's result.
    pub fn step_interruptible(
        &mut self,
        actions: &[f64],
        out: StepBuffers<'_>,
        chunk: usize,
        mut interrupted: impl FnMut() -> bool,
    ) -> Result<Option<usize>> {
        self.check_actions(actions)?;
        self.check_buffers(&out)?;
        if !self.autoreset {
            let ended: Vec<usize> = (0..self.cars.len()).filter(|&i| self.cars[i].needs_reset()).collect();
            if !ended.is_empty() {
                let shown: Vec<String> = ended.iter().take(10).map(|i| i.to_string()).collect();
                let more =
                    if ended.len() > 10 { format!(" and {} more", ended.len() - 10) } else { String::new() };
                return Err(Error::invalid(
                    "step",
                    format!("cars [{}]{more} whose episode ended", shown.join(", ")),
                    "cars whose episode is running: autoreset is off, so reset the cars whose \
                     episode ended first (a reset with a mask of them)",
                ));
            }
        }
        let d = self.obs_dim;
        let chunk = (chunk / LANES).max(1) * LANES;
        let ad = self.action_dim();
        let prefetch = self.cars.len() >= PREFETCH_MIN_CARS;
        let mut rest = Part { cars: &mut self.cars, actions, ad, out, prefetch };
        let mut done = 0;
        loop {
            let k = rest.cars.len().min(chunk);
            let last = k == rest.cars.len();
            let (part, tail) = rest.split(k, d);
            match &self.pool {
                Some(pool) if part.cars.len() >= PARALLEL_THRESHOLD => {
                    let threads = pool.current_num_threads();
                    pool.install(|| part.step_threads(0, threads, d))
                }
                _ => part.step_serial(d),
            }
            done += k;
            if last {
                return Ok(None);
            }
            if interrupted() {
                return Ok(Some(done));
            }
            rest = tail;
        }
    }

    /// One reference controller of `config` per car, for [`Batch::reference_actions`].
    pub fn reference_policy(&self, config: &ControllerConfig) -> Result<ReferencePolicy> {
        ReferencePolicy::new(config, self.cars[0].config(), self.cars.len())
    }

    /// The actions (N×[`Batch::action_dim`], row-major, written into `out`) that `policy`'s controllers choose for
    /// the coming control period, one controller per car against its own car (see
    /// [`crate::rl::policy`]). Call once per step, before [`Batch::step`]; controllers are reset
    /// when their car starts a new episode. Deterministic whatever the thread count.
    pub fn reference_actions(&self, policy: &mut ReferencePolicy, out: &mut [f32]) -> Result<()> {
        let n = self.cars.len();
        check_len("reference policy cars", policy.len(), n)?;
        let ad = self.action_dim();
        check_len("actions buffer", out.len(), ad * n)?;
        if policy.mode() != self.cars[0].config().action_mode {
            return Err(Error::invalid(
                "reference policy",
                format!("{:?}", policy.mode()),
                "the action mode of the batch it was built for",
            ));
        }
        let (controllers, slots) = policy.parts();
        let prefetch = n >= PREFETCH_MIN_CARS;
        match &self.pool {
            Some(pool) if n >= PARALLEL_THRESHOLD => pool.install(|| {
                const TASK: usize = MIN_CARS_PER_TASK;
                self.cars
                    .par_chunks(TASK)
                    .zip(controllers.par_chunks_mut(TASK))
                    .zip(slots.par_chunks_mut(TASK))
                    .zip(out.par_chunks_mut(ad * TASK))
                    .for_each(|(((cars, c), s), o)| act_serial(cars, c, s, o, ad, prefetch))
            }),
            _ => act_serial(&self.cars, controllers, slots, out, ad, prefetch),
        }
        Ok(())
    }
}

/// [`policy::act`] of each car's controller in turn (with `prefetch`, the controller
/// [`ACT_AHEAD`] places on and its car prefetched).
fn act_serial(
    cars: &[EnvCar],
    controllers: &mut [Box<dyn crate::control::Controller>],
    slots: &mut [policy::Slot],
    out: &mut [f32],
    ad: usize,
    prefetch: bool,
) {
    let gain = cars.first().is_some_and(|c| c.config().action_mode == ActionMode::Gain);
    for (k, ((car, s), o)) in cars.iter().zip(slots.iter_mut()).zip(out.chunks_exact_mut(ad)).enumerate() {
        if let (true, Some(next), Some(c)) =
            (prefetch, cars.get(k + ACT_AHEAD), controllers.get(k + ACT_AHEAD))
        {
            if gain {
                c.prefetch_schedule();
            } else {
                c.prefetch();
            }
            crate::cache::prefetch_slice(std::slice::from_ref(next));
        }
        policy::act(car, controllers[k].as_mut(), s, o);
    }
}

/// How many cars ahead of the one it asks [`Batch::reference_actions`] prefetches.
const ACT_AHEAD: usize = 2;
