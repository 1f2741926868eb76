//! `read_experience` and `simulate`: the experience log (what a ceiling camera sees, one
//! JSON line a frame) read and checked by the core, and written by the store's writer
//! that `househelper simulate` uses, with the GIL released.

use std::io::BufReader;
use std::path::PathBuf;
use std::sync::Arc;

use househelper_core::{
    Baseline, Controller, Frame, House, Named, QTable, Sees, Settings, StartDistribution, check_memory,
    default_max_memory, limits, policy_bytes, read_experience as read_log, solver_bytes,
};
use househelper_store::{PolicyFile, Simulation, check_experience_output, write_experience};
use pyo3::exceptions::{PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::args::{count, count_u32};
use crate::errors;
use crate::policy::PyPolicy;

/// Reads an experience log (one JSON object a line: ``episode``, ``step``, ``robot``,
/// ``obstacles``, ``human``, ``ball``) of ``house`` (a ``House`` or a layout file's path;
/// the default house when ``None``) and checks every line against the rules: a cell off the map or on furniture, a wrong
/// number of obstacles, objects where no episode shows them, a step out of order, a
/// frame after a terminal one, two frames that no step explains.
///
/// Returns a dict: ``segments``, the runs of consecutive good frames of one episode (a
/// bad line ends a run), each frame a dict as its JSON line has it; ``bad``, the bad
/// lines as ``(line, reason)`` pairs (lines from 1); ``lines``, the lines read (empty
/// ones, which are ignored, included). With ``strict=True`` the first bad line raises
/// ``ValueError`` naming its line and reason. A missing file raises
/// ``FileNotFoundError`` (another that cannot be read, an ``OSError``) naming it, as
/// ``train(experience=...)`` does; a file whose first line is not text (a binary file,
/// such as a policy file) is not an experience log: ``ValueError`` naming it, strict or
/// not. The GIL is released while the file is read.
#[pyfunction]
#[pyo3(signature = (path, house=None, strict=false))]
pub fn read_experience<'py>(
    py: Python<'py>,
    path: &Bound<'py, PyAny>,
    house: Option<&Bound<'py, PyAny>>,
    strict: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let path: PathBuf = path.extract()?;
    let house = crate::house::house_or_default(house, "house")?;
    let file = std::fs::File::open(&path)
        .map_err(|e| errors::io(&e, format!("cannot read the experience log `{}`: {e}", path.display())))?;
    let log = py.detach(|| read_log(&house, BufReader::new(file), strict)).map_err(|e| match e {
        househelper_core::Error::Experience { line, reason } => {
            PyValueError::new_err(format!("experience log `{}` line {line}: {reason}", path.display()))
        }
        e @ househelper_core::Error::NotExperienceLog { .. } => {
            PyValueError::new_err(format!("`{}` is {e}", path.display()))
        }
        e => PyOSError::new_err(format!("experience log `{}`: {e}", path.display())),
    })?;
    let segments = PyList::empty(py);
    for segment in &log.segments {
        let frames = PyList::empty(py);
        for frame in segment {
            frames.append(frame_dict(py, &house, frame)?)?;
        }
        segments.append(frames)?;
    }
    let out = PyDict::new(py);
    out.set_item("segments", segments)?;
    out.set_item("bad", log.bad.iter().map(|b| (b.line, b.reason.as_str())).collect::<Vec<_>>())?;
    out.set_item("lines", log.lines)?;
    Ok(out)
}

/// A frame as its JSON line has it: cells as `[x, y]` lists, `ball` `None` when held.
fn frame_dict<'py>(py: Python<'py>, house: &House, frame: &Frame) -> PyResult<Bound<'py, PyDict>> {
    let s = house.situations().situation(frame.parts);
    let xy = |c: househelper_core::Cell| [c.x, c.y];
    let d = PyDict::new(py);
    d.set_item("episode", frame.episode)?;
    d.set_item("step", frame.step)?;
    d.set_item("robot", xy(s.robot))?;
    d.set_item("obstacles", s.obstacles.cells().iter().map(|&c| xy(c)).collect::<Vec<_>>())?;
    d.set_item("human", xy(s.human))?;
    d.set_item("ball", s.ball.map(xy))?;
    Ok(d)
}

/// Who acts in `simulate`: a baseline, or a learned table (held here, or by a `Policy`).
enum Acting {
    Baseline(Baseline),
    Learned(Arc<QTable>),
}

/// Plays ``episodes`` episodes (``5e3`` works) and writes what a ceiling camera sees, a
/// frame a step, as an experience log at ``path``: the log ``househelper simulate``
/// writes for the same arguments, byte for byte. ``policy`` is a baseline's name
/// (``random``, ``astar``, ``astar-replan``, ``optimal``), a policy file's path (its
/// default run plays greedily) or a ``Policy``; ``house`` (a ``House`` or a layout
/// file's path) defaults to the policy's house (the default house for a baseline), and
/// another house than a policy's is refused.
/// Episode ``e`` starts and draws as episode ``e`` of a training run seeded ``seed``
/// (``start``: ``uniform`` or ``layout``), at most ``max_steps`` steps.
///
/// The log is written to a temporary file next to ``path`` and renamed, so a failure
/// leaves nothing half-written; an existing ``path`` is replaced only with
/// ``force=True``, and only if it is an experience log. Returns the number of frames
/// (lines) written. The GIL is released while the episodes play.
#[pyfunction]
#[pyo3(
    signature = (path, episodes, policy=None, house=None, seed=None, start="uniform", max_steps=None, force=false),
    text_signature = "(path, episodes, policy='random', house=None, seed=1, start='uniform', max_steps=100, force=False)"
)]
#[allow(clippy::too_many_arguments)]
pub fn simulate(
    py: Python<'_>,
    path: &Bound<'_, PyAny>,
    episodes: &Bound<'_, PyAny>,
    policy: Option<&Bound<'_, PyAny>>,
    house: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
    start: &str,
    max_steps: Option<&Bound<'_, PyAny>>,
    force: bool,
) -> PyResult<u64> {
    let path: PathBuf = path.extract()?;
    let episodes = count(episodes, "episodes", limits::EPISODES)?;
    let seed = seed.map_or(Ok(1), |s| count(s, "seed", limits::SEED))?;
    let max_steps = max_steps.map_or(Ok(Settings::DEFAULT.max_steps), |m| count_u32(m, "max_steps", limits::STEPS))?;
    let start = StartDistribution::parse(start).map_err(|e| errors::config(&e))?;
    // Before any work (solving for `optimal` takes seconds).
    py.detach(|| check_experience_output(&path, force)).map_err(|e| errors::store(&e, false))?;
    let (own, acting) = acting(py, policy)?;
    let house = crate::house::house_opt(house, "house")?;
    let house = match (house, own) {
        (Some(h), Some(own)) if h.layout() != own.layout() => {
            return Err(PyValueError::new_err(
                "the policy was trained on another house than `house`; pass house=None (the policy's own house is \
                 used) or train on that house",
            ));
        }
        (Some(h), _) => h,
        (None, Some(own)) => own,
        (None, None) => Arc::new(House::default()),
    };
    if start == StartDistribution::Layout && house.start().is_none() {
        return Err(PyValueError::new_err("start='layout' needs a house with a start, and this one has none"));
    }
    let write = || -> PyResult<u64> {
        let own = match &acting {
            Acting::Learned(q) => Some(Controller::Greedy(q.as_ref())),
            Acting::Baseline(_) => None,
        };
        let controller = match (&acting, &own) {
            // Through its view of the house's states (the identity but on a goal house,
            // whose destinations it does not see: SPEC §10).
            (_, Some(own)) => own.seen_through(&house, Sees::of(&house)).map_err(|e| errors::config(&e))?,
            (Acting::Learned(_), None) => unreachable!("a learned policy has its controller"),
            (Acting::Baseline(b), _) => {
                if *b == Baseline::Optimal {
                    let bytes = solver_bytes(&house, true, max_steps);
                    check_memory(
                        "the optimal policy (its actions for every step to go)",
                        bytes,
                        &house,
                        default_max_memory(),
                    )
                    .map_err(|e| errors::config(&e))?;
                }
                Controller::baseline(&house, *b, max_steps).map_err(|e| errors::config(&e))?
            }
        };
        let simulation = Simulation { house: &house, controller: &controller, start, max_steps, seed };
        let written = write_experience(&path, &simulation, 0..episodes, force).map_err(|e| errors::store(&e, false))?;
        Ok(written.frames)
    };
    py.detach(write)
}

/// The policy of `simulate`: a baseline's name, a `Policy`, or a policy file's path
/// (read with the GIL released); with its house when it has one.
fn acting(py: Python<'_>, policy: Option<&Bound<'_, PyAny>>) -> PyResult<(Option<Arc<House>>, Acting)> {
    let Some(policy) = policy else { return Ok((None, Acting::Baseline(Baseline::Random))) };
    if let Ok(p) = policy.cast::<PyPolicy>() {
        let p = p.get();
        return Ok((Some(Arc::clone(&p.made_for)), Acting::Learned(Arc::clone(&p.q))));
    }
    if let Ok(name) = policy.extract::<String>()
        && let Some(b) = <Baseline as househelper_core::Named>::from_name(&name)
    {
        return Ok((None, Acting::Baseline(b)));
    }
    let path: PathBuf = policy
        .extract()
        .map_err(|_| PyTypeError::new_err("policy must be a baseline's name, a policy file's path or a Policy"))?;
    if !path.exists() {
        return Err(PyValueError::new_err(format!(
            "policy `{}` is neither a baseline ({}) nor an existing policy file",
            path.display(),
            <Baseline as househelper_core::Named>::choices()
        )));
    }
    let read = || -> househelper_store::Result<(House, QTable)> {
        let file = PolicyFile::open(&path)?;
        let run = file.default_run().run_id;
        if let Err(e) =
            check_memory("the policy's Q table", policy_bytes(file.house()), file.house(), default_max_memory())
        {
            return Err(househelper_store::Error::Output(e.to_string()));
        }
        Ok((file.house().clone(), file.q_table(run)?))
    };
    let (house, q) = py.detach(read).map_err(|e| errors::store(&e, true))?;
    Ok((Some(Arc::new(house)), Acting::Learned(Arc::new(q))))
}
