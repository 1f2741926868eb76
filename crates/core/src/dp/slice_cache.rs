//! A policy planned on demand ([`SlicePolicy`]): the model learner's plan law (by
//! picture, or by picture and heading, or per cell: [`PlanLaw`]) and planner settings,
//! and a cache of (human, ball) slices bounded in bytes, each planned by
//! [`SlicePlanner`] the first time a decision needs it.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

use crate::dp::slice_plan::{HeldPlan, PhasePlan, SlicePlanner};
use crate::{Action, Criterion, Error, House, Parts, PlanLaw, Result, Until, best_lowest};

/// One phase of a slice as a greedy policy needs it, slice-local
/// ([`StateIndex::slice_index`](crate::StateIndex::slice_index)): in each state its greedy action (ties to the lowest id)
/// and that action's Q value, or [`PhaseRows::NO_STEP`] where no step starts. Five
/// bytes a state, in memory and in a policy file alike.
#[derive(Debug, Clone, PartialEq)]
pub struct PhaseRows {
    actions: Vec<u8>,
    values: Vec<f32>,
}

impl PhaseRows {
    /// The action code of a state no step starts from ([`Situations::is_live`](crate::Situations::is_live) false).
    pub const NO_STEP: u8 = u8::MAX;

    /// The rows of the phase of `human` and `ball` whose Q rows are `q` (one a state,
    /// slice-local, as [`SlicePlanner`] gives them).
    pub fn from_q(house: &House, human: u32, ball: u32, q: &[[f32; 4]]) -> PhaseRows {
        let free = house.grid().free_cells().len();
        let mut actions = Vec::with_capacity(q.len());
        let mut values = Vec::with_capacity(q.len());
        for (i, row) in q.iter().enumerate() {
            let p = Parts { robot: (i % free) as u32, obstacle: (i / free) as u64, human, ball };
            if house.situations().is_live(p) {
                let best = best_lowest(row);
                actions.push(best.id());
                values.push(row[usize::from(best.id())]);
            } else {
                actions.push(Self::NO_STEP);
                values.push(0.0);
            }
        }
        PhaseRows { actions, values }
    }

    /// Rows of `actions` (an action id, or [`PhaseRows::NO_STEP`]) and `values`, as a
    /// policy file stores them; `None` unless they are as many. (The file's reader
    /// checks them against the house.)
    pub fn from_parts(actions: Vec<u8>, values: Vec<f32>) -> Option<PhaseRows> {
        (actions.len() == values.len()).then_some(PhaseRows { actions, values })
    }

    /// Its states.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// Whether it has no states.
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }

    /// The greedy action in slice-local state `i`: `Up` where no step starts (as the
    /// argmax of a row of zeros).
    #[inline]
    pub fn best_action(&self, i: usize) -> Action {
        Action::ALL.get(usize::from(self.actions[i])).copied().unwrap_or(Action::Up)
    }

    /// The Q value of the greedy action in slice-local state `i` (0 where no step
    /// starts).
    #[inline]
    pub fn value(&self, i: usize) -> f32 {
        self.values[i]
    }

    /// Each state's action code: an action id, or [`PhaseRows::NO_STEP`].
    pub fn actions(&self) -> &[u8] {
        &self.actions
    }

    /// Each state's value.
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// The bytes a phase of `states` states takes.
    pub fn bytes(states: usize) -> u64 {
        states as u64 * 5
    }
}

/// The rows of one phase of a slice, shared.
pub type SliceRows = Arc<PhaseRows>;

/// A human's phases by ball, with their rows (slice-local).
pub type HumanPhases = Vec<(u32, PhaseRows)>;

/// Where a [`SlicePolicy`] reads the phases planned before (a policy file) instead of
/// planning them again: asked when a decision first needs a phase.
pub trait SliceSource: Send + Sync {
    /// Whether it holds the phase of `human` and `ball`.
    fn holds(&self, human: u32, ball: u32) -> bool;

    /// Every phase it holds of `human`, by ball, with their rows (one read of a
    /// policy file gives them all); an error says why they cannot be read.
    fn phases(&self, human: u32) -> std::result::Result<HumanPhases, String>;
}

/// Where a [`SlicePolicy`] keeps the phases it plans (a policy file), so that a later
/// policy reads them instead of planning them again: told of each phase planned, never
/// of one read from its source.
pub trait SliceSink: Send + Sync {
    /// Keeps the rows of the phase of `human` and `ball`; an error says why they were
    /// not kept (the policy goes on without keeping them).
    fn planned(&self, human: u32, ball: u32, rows: &PhaseRows) -> std::result::Result<(), String>;
}

/// A greedy policy on the law `law` (the model learner's [`PlanLaw`]: on a house whose
/// obstacles walk with headings, by (picture, heading) or per cell when its estimate's
/// tests find they matter) whose (human, ball) slices are planned when first needed ([`SlicePlanner`] with `criterion` until `until`) and kept in a cache of at
/// most about `budget` bytes, the least recently used dropped first. Planning is a
/// function of the law, the settings and the slice alone, so a slice's rows are the
/// same bits whichever thread plans it, in whatever order the slices are met, and
/// whether it was planned before, dropped and planned again, or read from a policy
/// file ([`SlicePolicy::insert`]).
///
/// ```
/// use househelper_core::{Criterion, EstimatedLaw, House, Rewards, SlicePolicy, Until};
///
/// let house = House::from_toml("width = 4\nheight = 3\n").unwrap();
/// let law = EstimatedLaw::of(house.walk().random().unwrap());
/// let policy =
///     SlicePolicy::new(&house, law, Criterion::discounted(&Rewards::SPEC, 0.95), Until::MODEL, 1 << 26).unwrap();
/// let start = house.situations().parts(&house.situations().situation(househelper_core::Parts { robot: 0, obstacle: 5, human: 11, ball: 3 })).unwrap();
/// let first = policy.best_action(start); // plans the slice of human 11 and ball 3
/// assert_eq!(policy.best_action(start), first); // a lookup
/// assert_eq!(policy.planned(), 2); // its fetch phase and its human's held phase
/// ```
pub struct SlicePolicy {
    house: House,
    law: PlanLaw,
    criterion: Criterion,
    until: Until,
    budget: u64,
    cache: Mutex<Cache>,
    source: Option<Box<dyn SliceSource>>,
    sink: Option<Box<dyn SliceSink>>,
    /// The first error of the sink: the phases planned after it may not be kept.
    unsaved: Mutex<Option<String>>,
    /// The first error of the source: the phases it could not read were planned.
    damaged: Mutex<Option<String>>,
    planned: AtomicU64,
    /// The full Q rows of the phase [`SlicePolicy::q_values`] last planned.
    last_q: Mutex<Option<LastQ>>,
    /// Phases being planned now, at most [`SlicePolicy::planners`] at once, so that
    /// their planners' bytes stay within the bound.
    planning: (Mutex<u32>, std::sync::Condvar),
    sweeps: AtomicU32,
    /// The bits of the largest last change of a phase planned (a non-negative `f64`,
    /// whose bits order as the numbers do).
    change: AtomicU64,
}

/// The full Q rows of one phase, by (human, ball).
type LastQ = ((u32, u32), Arc<Vec<[f32; 4]>>);

/// A cache entry: filled once (by whoever needs it first), and the tick of its last use.
type Entry<T> = (Arc<OnceLock<T>>, u64);

/// The least recently used filled entry of `entries` that may be dropped (none but the
/// cache holds it, it is not `keep` and no [`Reading`] pins it), and its tick.
fn droppable_oldest<K: Copy + Eq + std::hash::Hash, T>(
    entries: &HashMap<K, Entry<Arc<T>>>,
    keep: Option<K>,
    pinned: &HashMap<K, u32>,
) -> Option<(K, u64)> {
    entries
        .iter()
        .filter(|(key, e)| {
            e.0.get().is_some_and(|r| Arc::strong_count(r) == 1) && Some(**key) != keep && !pinned.contains_key(key)
        })
        .min_by_key(|e| e.1.1)
        .map(|(key, e)| (*key, e.1))
}

/// The cache's entries.
#[derive(Default)]
struct Cache {
    tick: u64,
    bytes: u64,
    /// A human's held phase as planning needs it (its values and laws).
    held: HashMap<u32, Entry<Arc<HeldPlan>>>,
    /// The rows of a phase, by (human, ball) (the ball [`crate::Grid::held`] for the held
    /// phase).
    rows: HashMap<(u32, u32), Entry<SliceRows>>,
    /// The held plans and rows [`Reading`]s keep, with their numbers of readers: never
    /// dropped while they have one.
    pinned_held: HashMap<u32, u32>,
    pinned_rows: HashMap<(u32, u32), u32>,
}

/// A phase kept in the cache while it is read ([`SlicePolicy::reading`]): its rows,
/// its human's held rows and the held plan its human's next fetch phase is planned
/// against, none dropped until the last reading of them ends.
pub struct Reading<'a> {
    policy: &'a SlicePolicy,
    human: u32,
    ball: u32,
}

impl Reading<'_> {
    /// The phases it keeps: its own and its human's held one.
    fn keys(&self) -> [(u32, u32); 2] {
        [(self.human, self.ball), (self.human, self.policy.house.grid().held())]
    }
}

impl Drop for Reading<'_> {
    fn drop(&mut self) {
        let mut cache = self.policy.cache.lock().expect("the cache's lock");
        let less = |n: &mut u32| {
            *n -= 1;
            *n > 0
        };
        if let Some(n) = cache.pinned_held.get_mut(&self.human)
            && !less(n)
        {
            cache.pinned_held.remove(&self.human);
        }
        for key in self.keys() {
            if let Some(n) = cache.pinned_rows.get_mut(&key)
                && !less(n)
            {
                cache.pinned_rows.remove(&key);
            }
        }
    }
}

impl std::fmt::Debug for SlicePolicy {
    // The source is a file or a test's table: its name says nothing more.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SlicePolicy")
            .field("criterion", &self.criterion)
            .field("until", &self.until)
            .field("budget", &self.budget)
            .field("planned", &self.planned())
            .finish_non_exhaustive()
    }
}

/// Two policies planned on demand are equal when they plan the same slices the same
/// way (house, law and settings): their decisions are then the same, whatever their
/// caches hold.
impl PartialEq for SlicePolicy {
    fn eq(&self, other: &SlicePolicy) -> bool {
        self.house.layout() == other.house.layout()
            && self.law == other.law
            && self.criterion == other.criterion
            && self.until == other.until
    }
}

impl SlicePolicy {
    /// The policy of `law` on `house`, planned with `criterion` until `until`, its
    /// slices in about `budget` bytes; refused ([`Error::Memory`]) when `budget` cannot
    /// hold the planning of one slice ([`SlicePolicy::slice_bytes`]), and
    /// ([`Error::Config`]) when `law` is a law per cell of a house with another number
    /// of free cells.
    pub fn new(
        house: &House,
        law: impl Into<PlanLaw>,
        criterion: Criterion,
        until: Until,
        budget: u64,
    ) -> Result<Self> {
        let law = law.into();
        if let PlanLaw::Cell(cells) = &law
            && cells.cells() != house.grid().free_cells().len()
        {
            return Err(Error::Config(format!(
                "a law per cell of {} free cells cannot plan a house of {}",
                cells.cells(),
                house.grid().free_cells().len()
            )));
        }
        let need = SlicePolicy::slice_bytes(house);
        if budget < need {
            return Err(Error::Memory {
                what: format!(
                    "the slice cache of a policy planned on demand (one (human, ball) slice of {} states a phase, \
                     planned)",
                    house.states().slice_states()
                ),
                bytes: need,
                states: house.states().count() as u64,
                limit: budget,
            });
        }
        Ok(SlicePolicy {
            house: house.clone(),
            law,
            criterion,
            until,
            budget,
            cache: Mutex::new(Cache::default()),
            source: None,
            sink: None,
            unsaved: Mutex::new(None),
            damaged: Mutex::new(None),
            planned: AtomicU64::new(0),
            last_q: Mutex::new(None),
            planning: (Mutex::new(0), std::sync::Condvar::new()),
            sweeps: AtomicU32::new(0),
            change: AtomicU64::new(0),
        })
    }

    /// This policy reading the phases `source` holds from it when a decision first
    /// needs them, instead of planning them (the same bits either way).
    #[must_use]
    pub fn with_source(self, source: Box<dyn SliceSource>) -> Self {
        SlicePolicy { source: Some(source), ..self }
    }

    /// How many phases may be planned at once within the bound: each planner's bytes
    /// ([`SlicePlanner::bytes`]) are counted in the cache while it plans.
    fn planners(&self) -> u32 {
        (self.budget / Self::slice_bytes(&self.house)).clamp(1, u64::from(u32::MAX)) as u32
    }

    /// Runs `plan` (a phase's planning) once fewer than [`SlicePolicy::planners`] others
    /// plan, its planner's bytes counted in the cache meanwhile (older entries dropped
    /// to make room), so that the bound holds at the peak on any number of threads.
    fn planning<T>(&self, plan: impl FnOnce() -> T) -> T {
        let (count, free) = &self.planning;
        {
            let mut n = count.lock().expect("the planners' lock");
            while *n >= self.planners() {
                n = free.wait(n).expect("the planners' lock");
            }
            *n += 1;
        }
        let scratch = SlicePlanner::<PlanLaw>::bytes(&self.house);
        self.account(scratch, None, None);
        let out = plan();
        {
            let mut cache = self.cache.lock().expect("the cache's lock");
            cache.bytes = cache.bytes.saturating_sub(scratch);
        }
        *count.lock().expect("the planners' lock") -= 1;
        free.notify_one();
        out
    }

    /// This policy keeping each phase it plans in `sink` (a policy file).
    #[must_use]
    pub fn with_sink(self, sink: Box<dyn SliceSink>) -> Self {
        SlicePolicy { sink: Some(sink), ..self }
    }

    /// Whether it keeps the phases it plans ([`SlicePolicy::with_sink`]).
    pub fn keeps(&self) -> bool {
        self.sink.is_some()
    }

    /// The first error of its sink: a phase planned that could not be kept.
    pub fn sink_error(&self) -> Option<String> {
        self.unsaved.lock().expect("the error's lock").clone()
    }

    /// Tells the sink of the rows of a phase just planned.
    fn keep(&self, human: u32, ball: u32, rows: &PhaseRows) {
        if let Some(sink) = &self.sink
            && let Err(e) = sink.planned(human, ball, rows)
        {
            self.unsaved.lock().expect("the error's lock").get_or_insert(e);
        }
    }

    /// The least bytes a cache needs: the planning of one slice ([`SlicePlanner::bytes`])
    /// and the rows of its two phases kept.
    pub fn slice_bytes(house: &House) -> u64 {
        SlicePlanner::<PlanLaw>::bytes(house) + 2 * Self::rows_bytes(house)
    }

    fn rows_bytes(house: &House) -> u64 {
        PhaseRows::bytes(house.states().slice_states())
    }

    fn held_bytes(house: &House, held: &HeldPlan) -> u64 {
        house.states().slice_states() as u64 * 24 + held.laws_bytes()
    }

    /// The house its slices are of: a house's policy index ([`House::policy_house`]:
    /// for a goal-walk house, the heading index of its map).
    pub fn house(&self) -> &House {
        &self.house
    }

    /// The law the slices are planned on.
    pub fn law(&self) -> &PlanLaw {
        &self.law
    }

    /// What the slices maximise.
    pub fn criterion(&self) -> Criterion {
        self.criterion
    }

    /// When a slice's value iteration stops.
    pub fn until(&self) -> Until {
        self.until
    }

    /// The cache's bound, in bytes.
    pub fn budget(&self) -> u64 {
        self.budget
    }

    /// Phases planned so far (a slice is its fetch phase and its human's held phase);
    /// those read from a file are not counted.
    pub fn planned(&self) -> u64 {
        self.planned.load(Ordering::Relaxed)
    }

    /// The most sweeps any phase planned so far took.
    pub fn sweeps(&self) -> u32 {
        self.sweeps.load(Ordering::Relaxed)
    }

    /// The largest change of a value in the last sweep but one of any phase planned so
    /// far.
    pub fn change(&self) -> f64 {
        f64::from_bits(self.change.load(Ordering::Relaxed))
    }

    /// Counts a phase planned.
    fn count(&self, plan: &PhasePlan) {
        self.planned.fetch_add(1, Ordering::Relaxed);
        self.sweeps.fetch_max(plan.sweeps, Ordering::Relaxed);
        self.change.fetch_max(plan.change.max(0.0).to_bits(), Ordering::Relaxed);
    }

    /// The greedy action in `p` (ties to the lowest id; `Up` where no step starts),
    /// planning its slice first if it is not in the cache.
    #[inline]
    pub fn best_action(&self, p: Parts) -> Action {
        self.rows(p.human, p.ball).best_action(self.house.states().slice_index(p))
    }

    /// The Q value of the greedy action in `p` (0 where no step starts).
    pub fn value(&self, p: Parts) -> f32 {
        self.rows(p.human, p.ball).value(self.house.states().slice_index(p))
    }

    /// The four Q values in `p` (0 for a situation no step starts from). The cache
    /// keeps each phase's greedy actions and values only, so its full Q rows are
    /// planned (the same bits as ever) and the last phase's kept for the next call.
    pub fn q_values(&self, p: Parts) -> [f32; 4] {
        let key = (p.human, p.ball);
        let i = self.house.states().slice_index(p);
        if let Some((k, q)) = &*self.last_q.lock().expect("the lock of the last Q rows")
            && *k == key
        {
            return q[i];
        }
        let held = self.held(p.human);
        let q = if p.ball == self.house.grid().held() {
            held.plan.q.clone()
        } else {
            let plan = self.planning(|| {
                SlicePlanner::new(&self.house, &self.law, self.criterion, self.until).fetch(&held, p.ball)
            });
            self.count(&plan);
            plan.q
        };
        let row = q[i];
        *self.last_q.lock().expect("the lock of the last Q rows") = Some((key, Arc::new(q)));
        row
    }

    /// The Q rows of the phase of human `human` and ball `ball` ([`crate::Grid::held`] for
    /// the held phase), planned if they are not in the cache.
    pub fn rows(&self, human: u32, ball: u32) -> SliceRows {
        let cell = self.entry_rows(human, ball);
        let mut fresh = false;
        // The held plan is kept in use until its rows are in the cache too, so that it
        // is not dropped in between.
        let mut keep = None;
        let rows = cell.get_or_init(|| {
            fresh = true;
            if let Some(rows) = self.read_source(human, ball) {
                return Arc::new(rows);
            }
            let held = self.held(human);
            let rows = if ball == self.house.grid().held() {
                PhaseRows::from_q(&self.house, human, ball, &held.plan.q)
            } else {
                let plan = self.planning(|| {
                    SlicePlanner::new(&self.house, &self.law, self.criterion, self.until).fetch(&held, ball)
                });
                self.count(&plan);
                keep = Some(held);
                PhaseRows::from_q(&self.house, human, ball, &plan.q)
            };
            self.keep(human, ball, &rows);
            Arc::new(rows)
        });
        let rows = Arc::clone(rows);
        if fresh {
            self.account(Self::rows_bytes(&self.house), Some((human, ball)), None);
            // A slice is its fetch phase and its human's held phase: the cache (and a
            // file written from it) holds both.
            if ball != self.house.grid().held() {
                self.rows(human, self.house.grid().held());
            }
        }
        drop(keep);
        rows
    }

    /// The rows of the phase of `human` and `ball` read from the source, the human's
    /// other phases there put in the cache beside them; `None` where the source does
    /// not hold it, or cannot read it (then it is planned, to the same bits).
    fn read_source(&self, human: u32, ball: u32) -> Option<PhaseRows> {
        let source = self.source.as_ref().filter(|s| s.holds(human, ball))?;
        let mut mine = None;
        let phases = source.phases(human).map_err(|e| {
            self.damaged.lock().expect("the error's lock").get_or_insert(e);
        });
        for (b, rows) in phases.ok()? {
            if b == ball {
                mine = Some(rows);
            } else if !self.has(human, b) {
                self.insert(human, b, rows);
            }
        }
        mine
    }

    /// Keeps the phase of `human` and `ball` in the cache while the [`Reading`] lives
    /// (with its human's held phase and held plan), whatever else the cache takes in:
    /// a reader of one phase after another (an evaluation, by human then ball) plans
    /// each once on any number of threads. The cache may pass its bound by the phases
    /// being read.
    pub fn reading(&self, human: u32, ball: u32) -> Reading<'_> {
        let reading = Reading { policy: self, human, ball };
        let mut cache = self.cache.lock().expect("the cache's lock");
        *cache.pinned_held.entry(human).or_default() += 1;
        for key in reading.keys() {
            *cache.pinned_rows.entry(key).or_default() += 1;
        }
        reading
    }

    /// The first error of the source, if a phase it holds could not be read (that phase
    /// was planned instead, to the bits it should have held).
    pub fn source_error(&self) -> Option<String> {
        self.damaged.lock().expect("the error's lock").clone()
    }

    /// Whether the cache holds the rows of the phase of `human` and `ball`.
    pub fn has(&self, human: u32, ball: u32) -> bool {
        let cache = self.cache.lock().expect("the cache's lock");
        cache.rows.get(&(human, ball)).is_some_and(|(cell, _)| cell.get().is_some())
    }

    /// Puts the rows of the phase of `human` and `ball` in the cache (as read from a
    /// policy file, which holds the rows this policy plans); `rows` must have
    /// [`StateIndex::slice_states`](crate::StateIndex::slice_states) states.
    pub fn insert(&self, human: u32, ball: u32, rows: PhaseRows) {
        assert_eq!(rows.len(), self.house.states().slice_states(), "one row a state of the phase");
        let cell = self.entry_rows(human, ball);
        if cell.set(Arc::new(rows)).is_ok() {
            self.account(Self::rows_bytes(&self.house), Some((human, ball)), None);
        }
    }

    /// The phases in the cache now, by (human, ball), with their rows.
    pub fn cached(&self) -> Vec<((u32, u32), SliceRows)> {
        let cache = self.cache.lock().expect("the cache's lock");
        let mut out: Vec<_> =
            cache.rows.iter().filter_map(|(&key, (cell, _))| cell.get().map(|r| (key, Arc::clone(r)))).collect();
        out.sort_by_key(|e| e.0);
        out
    }

    /// The held phase of `human` as planning needs it, planned if it is not cached.
    fn held(&self, human: u32) -> Arc<HeldPlan> {
        let cell = {
            let mut cache = self.cache.lock().expect("the cache's lock");
            cache.tick += 1;
            let tick = cache.tick;
            let entry = cache.held.entry(human).or_insert_with(|| (Arc::new(OnceLock::new()), tick));
            entry.1 = tick;
            Arc::clone(&entry.0)
        };
        let mut fresh = false;
        let held = Arc::clone(cell.get_or_init(|| {
            fresh = true;
            let held =
                self.planning(|| SlicePlanner::new(&self.house, &self.law, self.criterion, self.until).held(human));
            self.count(&held.plan);
            Arc::new(held)
        }));
        if fresh {
            self.account(Self::held_bytes(&self.house, &held), None, Some(human));
        }
        held
    }

    /// The cache's cell of the rows of (`human`, `ball`), marked used now.
    fn entry_rows(&self, human: u32, ball: u32) -> Arc<OnceLock<SliceRows>> {
        let mut cache = self.cache.lock().expect("the cache's lock");
        cache.tick += 1;
        let tick = cache.tick;
        let entry = cache.rows.entry((human, ball)).or_insert_with(|| (Arc::new(OnceLock::new()), tick));
        entry.1 = tick;
        let cell = Arc::clone(&entry.0);
        // A human's held phase is in use while any of its phases is: it plans the next.
        if let Some(held) = cache.held.get_mut(&human) {
            held.1 = tick;
        }
        cell
    }

    /// Counts `added` bytes for an entry just filled (the rows of `rows`, or the held
    /// plan of `held`), marks it used now, then drops the least recently used filled
    /// entries but it while the cache is over its bound, never one in use elsewhere (a
    /// held plan planning a fetch phase, rows being read): so a slice in use is not
    /// planned twice, and the cache may pass its bound by the entries in use.
    fn account(&self, added: u64, rows: Option<(u32, u32)>, held: Option<u32>) {
        let house = &self.house;
        let mut cache = self.cache.lock().expect("the cache's lock");
        cache.bytes += added;
        cache.tick += 1;
        let tick = cache.tick;
        if let Some(e) = rows.and_then(|key| cache.rows.get_mut(&key)) {
            e.1 = tick;
        }
        if let Some(e) = held.and_then(|h| cache.held.get_mut(&h)) {
            e.1 = tick;
        }
        while cache.bytes > self.budget {
            let oldest_rows = droppable_oldest(&cache.rows, rows, &cache.pinned_rows);
            let oldest_held = droppable_oldest(&cache.held, held, &cache.pinned_held);
            match (oldest_rows, oldest_held) {
                (Some((key, t)), other) if other.is_none_or(|o| t <= o.1) => {
                    cache.rows.remove(&key);
                    cache.bytes = cache.bytes.saturating_sub(Self::rows_bytes(house));
                }
                (_, Some((human, _))) => {
                    let (cell, _) = cache.held.remove(&human).expect("found above");
                    let bytes = cell.get().map_or(0, |h| Self::held_bytes(house, h));
                    cache.bytes = cache.bytes.saturating_sub(bytes);
                }
                _ => break,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Controller, EstimatedLaw, EvalQuery, QTable, Rewards, State};

    /// A small house of two lazy obstacles: 66 sets of 12 free cells.
    fn small() -> House {
        House::from_toml("width = 4\nheight = 3\n[obstacles]\ncount = 2\nstay = 0.25\n").unwrap()
    }

    fn policy(house: &House, budget: u64) -> SlicePolicy {
        let law = EstimatedLaw::of(house.walk().random().unwrap());
        SlicePolicy::new(house, law, Criterion::discounted(&Rewards::SPEC, 0.95), Until::MODEL, budget).unwrap()
    }

    /// Every phase of the house, by (human, ball).
    fn phases(house: &House) -> Vec<(u32, u32)> {
        (0..house.grid().free_cells().len() as u32)
            .flat_map(|h| (0..=house.grid().held()).map(move |b| (h, b)))
            .collect()
    }

    #[test]
    fn a_slice_is_the_same_bits_whatever_the_order_the_threads_and_the_cache() {
        let house = small();
        let all = phases(&house);
        let one = policy(&house, u64::MAX);
        let first: Vec<SliceRows> = all.iter().map(|&(h, b)| one.rows(h, b)).collect();
        // A cache of one slice, the phases met backwards on three threads: each planned
        // again after it was dropped, to the same bits.
        let tight = policy(&house, SlicePolicy::slice_bytes(&house));
        let pool = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap();
        let again: Vec<PhaseRows> = pool.install(|| {
            use rayon::prelude::*;
            // The rows copied out, so that the cache may drop them.
            all.par_iter()
                .rev()
                .map(|&(h, b)| (*tight.rows(h, b)).clone())
                .collect::<Vec<_>>()
                .into_iter()
                .rev()
                .collect()
        });
        assert_eq!(first.iter().map(|rows| (**rows).clone()).collect::<Vec<_>>(), again);
        assert!(tight.cached().len() < all.len() / 4, "the tight cache dropped slices: {}", tight.cached().len());
        // Each phase is the slice planner's.
        let planner = SlicePlanner::new(&house, one.law(), one.criterion(), one.until());
        let held = planner.held(3);
        let fetch = planner.fetch(&held, 7).q;
        assert_eq!(*one.rows(3, 7), PhaseRows::from_q(&house, 3, 7, &fetch));
        assert_eq!(*one.rows(3, house.grid().held()), PhaseRows::from_q(&house, 3, house.grid().held(), &held.plan.q));
        // Its full Q rows are the planner's too, each greedy action's value the row's.
        let free = house.grid().free_cells().len();
        for (i, q) in fetch.iter().enumerate() {
            let p = Parts { robot: (i % free) as u32, obstacle: (i / free) as u64, human: 3, ball: 7 };
            assert_eq!(tight.q_values(p), *q, "state {i}");
            if house.situations().is_live(p) {
                assert_eq!(one.best_action(p), best_lowest(q));
                assert_eq!(one.value(p), q[usize::from(best_lowest(q).id())]);
            }
        }
    }

    #[test]
    fn an_evaluation_plans_each_slice_it_meets_once_and_counts_as_the_table_would() {
        let house = small();
        let on_demand = policy(&house, 4 * SlicePolicy::slice_bytes(&house));
        let query = EvalQuery { episodes: 3000, ..EvalQuery::default() };
        let grouped = query.run(&house, &Controller::OnDemand(&on_demand));
        // The same episodes in episode order, on a whole table of the same slices.
        let whole = policy(&house, u64::MAX);
        let mut rows = vec![[0.0f32; 4]; house.states().count()];
        for (h, b) in phases(&house) {
            let start = house.states().slice_start(h, b) as usize;
            // Each greedy action as a row whose argmax it is.
            let phase = whole.rows(h, b);
            for i in 0..house.states().slice_states() {
                if phase.actions()[i] != PhaseRows::NO_STEP {
                    rows[start + i][usize::from(phase.best_action(i).id())] = 1.0;
                }
            }
        }
        let q = QTable::from_rows(rows, 0..house.states().count() as State);
        assert_eq!(grouped, query.run(&house, &Controller::Greedy(&q)));
        // Its exact evaluation, slice by slice, is the whole table's.
        let sliced = crate::exact_evaluate(&house, &Controller::OnDemand(&on_demand), 40);
        let table = crate::exact_evaluate(&house, &Controller::Greedy(&q), 40);
        assert!((sliced.uniform.success - table.uniform.success).abs() <= 1e-9, "{sliced:?} {table:?}");
        assert!(sliced.uniform.success > 0.5, "{sliced:?}");
        assert_eq!(grouped.ends, query.run_on_demand(&house, &on_demand).ends);
        // A cache of four slices, and yet each slice met planned once: its fetch phase
        // and its human's held phase, by human then ball.
        let mut met: Vec<(u32, u32)> = (0..query.episodes)
            .map(|i| query.start.sample(&house, &mut crate::eval_rng(query.seed, i)))
            .flat_map(|p| [(p.human, p.ball), (p.human, house.grid().held())])
            .collect();
        met.sort_unstable();
        met.dedup();
        // On any number of threads: the phases being read are kept (`SlicePolicy::reading`),
        // so no thread's slices push another's held plan out before it is done.
        let humans = met.iter().filter(|p| p.1 == house.grid().held()).count() as u64;
        for threads in [1, 2, 4] {
            // A cache of one slice: every thread's phases push the others' out.
            let fresh = policy(&house, SlicePolicy::slice_bytes(&house));
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let again =
                pool.install(|| EvalQuery { episodes: 3000, ..EvalQuery::default() }.run_on_demand(&house, &fresh));
            assert_eq!(again.ends, grouped.ends, "{threads} threads");
            assert_eq!(fresh.planned(), met.len() as u64, "{threads} threads, {humans} held phases among them");
            let reading = fresh.cache.lock().unwrap();
            assert!(reading.pinned_held.is_empty() && reading.pinned_rows.is_empty(), "every reading ended");
        }
    }

    #[test]
    fn a_cache_too_small_for_one_slice_is_refused_naming_it() {
        let house = small();
        let law = EstimatedLaw::of(house.walk().random().unwrap());
        let need = SlicePolicy::slice_bytes(&house);
        let err = SlicePolicy::new(&house, law, Criterion::SUCCESS, Until::MODEL, need - 1).unwrap_err().to_string();
        assert!(err.starts_with("the slice cache of a policy planned on demand"), "{err}");
        assert!(err.contains(&crate::bytes_text(need)) && err.contains("792 states a phase"), "{err}");
    }
}
