//! The checked-in fixtures (`lawer fixtures` writes them): a compact snapshot per task that learns, golden
//! vectors of the trainer's `f64` evaluation for the runtime parity test, and the return the
//! host runtime gets on the snapshot (which the firmware must reproduce).

use crate::compact::compact;
use crate::flight::{fly, FlightError};
use crate::params::TrainParams;
use crate::policy::LawerPolicy;
use crate::train::train;
use lawer_shared::pendulum::Pendulum;
use lawer_shared::Task;
use rand::{Rng, SeedableRng};
use serde_json::json;

/// Seed, collections and support budget of the pendulum fixture.
pub const PENDULUM_FIXTURE: (u64, usize, usize) = (5, 20, 512);
/// The other budgets the same policy is compacted to (`budgets/pendulum-mM.lawer`), for the runtime's
/// cost against M (docs/firmware.md, docs/runtime.md).
pub const PENDULUM_BUDGETS: [usize; 3] = [256, 1024, 4096];

/// Golden states: the exploration-free trajectory from the bottom plus random states.
fn golden_states(policy: &LawerPolicy<2, 1>, task: &Pendulum) -> Vec<[f64; 2]> {
    let mut states = Vec::new();
    let mut s = task.fixed_start();
    for _ in 0..task.episode_steps() / 3 {
        states.push(s);
        for _ in 0..3 {
            s = task.step(&s, &policy.mean(&s)).next;
        }
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2024);
    let pi = std::f64::consts::PI;
    for _ in 0..50 {
        states.push([rng.gen_range(-pi..pi), rng.gen_range(-8.0..8.0)]);
    }
    states
}

/// The pendulum fixture: the compacted snapshot, its golden vectors and the return the host
/// runtime gets flying it (which the firmware must reproduce).
pub struct Fixture {
    /// The snapshot bytes.
    pub snapshot: Vec<u8>,
    /// The golden vectors and the recorded returns (`pendulum.golden.json`).
    pub golden: serde_json::Value,
    /// The runtime's return on the snapshot (`pendulum.return.txt`).
    pub runtime_return: f64,
    /// The return of the uncompacted policy (trainer, `f64`).
    pub full_return: f64,
    /// Support points of the snapshot.
    pub support_points: usize,
    /// Golden states.
    pub golden_states: usize,
    /// The same policy compacted to each of [`PENDULUM_BUDGETS`]: `(M, snapshot, runtime
    /// return)`.
    pub budgets: Vec<(usize, Vec<u8>, f64)>,
}

/// Trains, compacts and flies the pendulum fixture.
pub fn pendulum() -> Result<Fixture, FlightError> {
    let (task, settings) = (Pendulum::STANDARD, Pendulum::SETTINGS);
    let (seed, cycles, budget) = PENDULUM_FIXTURE;
    let params = TrainParams::new(seed, cycles, settings.max_transitions);
    let outcome = train::<_, 2, 1, 3>(&task, &settings, &params, |_| {});
    let mut full = outcome.policy;
    full.settings = format!("task=pendulum seed={seed} cycles={cycles} tau=4 L=150");
    let compacted = compact(&full, budget);
    let bytes = compacted.to_snapshot();
    let mut budgets = Vec::new();
    for m in PENDULUM_BUDGETS {
        let b = compact(&full, m).to_snapshot();
        let ret = fly(&b, &task, None, None)?.total_return;
        budgets.push((m, b, ret));
    }
    // Golden values come from the snapshot as stored (its f32 values read into f64), so the
    // parity test measures the runtime's f32 arithmetic alone.
    let stored = LawerPolicy::<2, 1>::from_snapshot(&bytes).map_err(FlightError::Load)?;
    let states = golden_states(&stored, &task);
    let outs: Vec<_> = states.iter().map(|s| stored.evaluate(s)).collect();
    let ep = fly(&bytes, &task, None, None)?;
    let golden = json!({
        "task": "pendulum",
        "seed": seed,
        "cycles": cycles,
        "budget": budget,
        "full_return": outcome.exported_return,
        "states": states,
        "mean": outs.iter().map(|o| o.mean[0]).collect::<Vec<_>>(),
        "std": outs.iter().map(|o| o.std[0]).collect::<Vec<_>>(),
        "kernel_weight": outs.iter().map(|o| o.kernel_weight).collect::<Vec<_>>(),
        "runtime_return": ep.total_return,
        "runtime_steps": ep.steps,
        "runtime_low_support_steps": ep.low_support_steps,
        "runtime_final_state": ep.final_state,
    });
    Ok(Fixture {
        support_points: stored.support.len(),
        snapshot: bytes,
        golden,
        runtime_return: ep.total_return,
        full_return: outcome.exported_return,
        golden_states: states.len(),
        budgets,
    })
}

/// The secret seed of the public test key the signed fixtures are signed with. It is public:
/// never sign a real policy with it.
pub const TEST_KEY_SEED: [u8; 32] = [0x42; 32];
/// The secret seed of the "other" key (a snapshot the firmware must refuse).
pub const OTHER_KEY_SEED: [u8; 32] = [0x43; 32];

/// The signed fixtures (`fixtures/signed/`), made from the pendulum fixture `snapshot`:
/// `pendulum.lawer` signed with the test key, `other-key.lawer` signed with another key,
/// `tampered.lawer` (the signed one with a payload byte changed and the CRC recomputed, so
/// only the signature can tell), and `test-key.pub`. Ed25519 signatures are deterministic,
/// so the files are too.
pub fn signed(snapshot: &[u8]) -> Result<Vec<(&'static str, Vec<u8>)>, FlightError> {
    use crate::signing;
    use lawer_shared::snapshot::{self, FLAG_SIGNED, HEADER_LEN, TRAILER_LEN};
    let key = signing::from_seed(&TEST_KEY_SEED);
    let other = signing::from_seed(&OTHER_KEY_SEED);
    let signed = signing::sign(snapshot, &key).map_err(FlightError::Load)?;
    let mut tampered = signed.clone();
    let payload_len = snapshot.len() - HEADER_LEN - TRAILER_LEN;
    // A byte in the middle of the support records: a different policy, same framing.
    tampered[HEADER_LEN + payload_len / 2] ^= 0x01;
    snapshot::seal(&mut tampered, payload_len, FLAG_SIGNED).map_err(FlightError::Load)?;
    let public = format!("{}\n", signing::to_hex(&signing::public_key(&key)));
    Ok(vec![
        ("pendulum.lawer", signed),
        (
            "other-key.lawer",
            signing::sign(snapshot, &other).map_err(FlightError::Load)?,
        ),
        ("tampered.lawer", tampered),
        ("test-key.pub", public.into_bytes()),
    ])
}

/// One fixed-point fixture: the quantized snapshot, the runtime's return on it and, for the
/// main fixture, its golden vectors.
pub struct QuantizedFixture {
    /// The fixed-point snapshot.
    pub snapshot: Vec<u8>,
    /// The runtime's return flying it (the firmware must reproduce it).
    pub runtime_return: f64,
    /// The runtime's return flying the `f32` snapshot it came from.
    pub f32_return: f64,
}

/// The fixed-point fixture made from an `f32` pendulum snapshot (no compaction: the same
/// support points, quantized).
pub fn quantized(f32_snapshot: &[u8]) -> Result<QuantizedFixture, String> {
    let task = Pendulum::STANDARD;
    let policy = LawerPolicy::<2, 1>::from_snapshot(f32_snapshot).map_err(|e| e.to_string())?;
    let snapshot = policy.to_quantized_snapshot()?;
    let flown = |b: &[u8]| fly(b, &task, None, None).map(|e| e.total_return);
    Ok(QuantizedFixture {
        runtime_return: flown(&snapshot).map_err(|e| e.to_string())?,
        f32_return: flown(f32_snapshot).map_err(|e| e.to_string())?,
        snapshot,
    })
}

/// The golden vectors of a fixed-point snapshot at `states` (the runtime's fixed-point
/// evaluation, which the trainer and the firmware run the same way).
pub fn quantized_golden(snapshot: &[u8], states: &[[f64; 2]]) -> Result<serde_json::Value, String> {
    let q = lawer_runtime::QuantizedPolicy::<2, 1>::load(snapshot).map_err(|e| e.to_string())?;
    let outs: Vec<_> = states
        .iter()
        .map(|s| q.evaluate(&s.map(|x| x as f32)).map_err(|e| e.to_string()))
        .collect::<Result<_, _>>()?;
    Ok(json!({
        "task": "pendulum",
        "states": states,
        "mean": outs.iter().map(|o| o.mean[0]).collect::<Vec<_>>(),
        "std": outs.iter().map(|o| o.std[0]).collect::<Vec<_>>(),
        "kernel_weight": outs.iter().map(|o| o.kernel_weight).collect::<Vec<_>>(),
    }))
}

/// The catch fixture (`pendulum-catch.lawer` and its fixed-point copy): the pendulum
/// fixture with a balancing catch at the upright, for flying the catch on target.
pub struct CatchFixture {
    /// The `f32` snapshot with the catch.
    pub snapshot: Vec<u8>,
    /// The runtime's return flying it.
    pub runtime_return: f64,
    /// Steps of that episode on which the catch replaced eq. 15's mean.
    pub catch_steps: usize,
    /// The fixed-point copy (the same catch, `f32`, after the fixed-point payload).
    pub quantized: Vec<u8>,
    /// The runtime's return flying the fixed-point copy.
    pub quantized_return: f64,
    /// Steps of that episode on which the catch acted.
    pub quantized_catch_steps: usize,
    /// The return of the snapshot without the catch.
    pub without_catch: f64,
    /// The laws the probes gave, of which the fixture carries one.
    pub laws: usize,
}

/// Seed of the catch fixture's probes.
pub const CATCH_FIXTURE_SEED: u64 = 5;

/// The catch fixture made from the `f32` pendulum fixture: [`crate::catch::probe`]s of the
/// simulated pendulum at the upright, [`crate::catch::laws`], and of those the law whose
/// snapshot returns most from the fixed start (as `lawer-guard-catch` chooses, on that one
/// start: a fixture for the target, not a learning result). Fails if no law is accepted or
/// the chosen one never acts in the episode (a fixture that does not exercise the catch).
pub fn catch(f32_snapshot: &[u8]) -> Result<CatchFixture, String> {
    let task = Pendulum::STANDARD;
    let err = |e: FlightError| e.to_string();
    let mut policy = LawerPolicy::<2, 1>::from_snapshot(f32_snapshot).map_err(|e| e.to_string())?;
    let kernel = policy.params.kernel;
    let centre = task.set_point().ok_or("the pendulum has no set point")?;
    let probes = crate::catch::probe(&task, &kernel, &centre, CATCH_FIXTURE_SEED, 0);
    let scale = crate::lq::ActionScale::of(&task.action_low(), &task.action_high());
    let laws = crate::catch::laws(&probes, &kernel, &scale, task.gamma(), &centre)
        .map_err(|e| format!("no catch law: {e:?}"))?;
    let without_catch = fly(f32_snapshot, &task, None, None)
        .map_err(err)?
        .total_return;
    let mut best: Option<(f64, Vec<u8>)> = None;
    for law in &laws {
        policy.catch = Some(*law);
        let bytes = policy.to_snapshot();
        let ret = fly(&bytes, &task, None, None).map_err(err)?.total_return;
        if best.as_ref().is_none_or(|(r, _)| ret > *r) {
            best = Some((ret, bytes));
        }
    }
    let (runtime_return, snapshot) = best.ok_or("no catch law")?;
    let chosen = LawerPolicy::<2, 1>::from_snapshot(&snapshot).map_err(|e| e.to_string())?;
    let quantized = chosen.to_quantized_snapshot()?;
    let quantized_return = fly(&quantized, &task, None, None)
        .map_err(err)?
        .total_return;
    let f32_policy = lawer_runtime::Policy::<2, 1>::load(&snapshot).map_err(|e| e.to_string())?;
    let q_policy =
        lawer_runtime::QuantizedPolicy::<2, 1>::load(&quantized).map_err(|e| e.to_string())?;
    let (catch_steps, quantized_catch_steps) = (
        steps_caught(&task, &f32_policy)?,
        steps_caught(&task, &q_policy)?,
    );
    if catch_steps == 0 || quantized_catch_steps == 0 {
        return Err("the chosen catch never acts from the fixed start".into());
    }
    Ok(CatchFixture {
        snapshot,
        runtime_return,
        catch_steps,
        quantized,
        quantized_return,
        quantized_catch_steps,
        without_catch,
        laws: laws.len(),
    })
}

/// Steps of the fixed-start episode flown by `policy` on which its catch acts.
fn steps_caught<P: CatchCarrier>(task: &Pendulum, policy: &P) -> Result<usize, String> {
    let mut s = task.fixed_start();
    let mut acted = 0;
    for _ in 0..task.episode_steps() {
        let x = s.map(|v| v as f32);
        acted += usize::from(policy.catch_acts(&x));
        let out = policy.evaluate(&x).map_err(|e| e.to_string())?;
        s = task.step(&s, &[f64::from(out.mean[0])]).next;
    }
    Ok(acted)
}

/// A runtime policy that may carry a catch: `f32` or fixed point.
trait CatchCarrier: lawer_runtime::controller::Evaluate<2, 1> {
    /// Whether the catch replaces the mean at `s`.
    fn catch_acts(&self, s: &[f32; 2]) -> bool;
}

impl CatchCarrier for lawer_runtime::Policy<'_, 2, 1> {
    fn catch_acts(&self, s: &[f32; 2]) -> bool {
        self.catch().is_some_and(|c| c.acts(self.params(), s))
    }
}

impl CatchCarrier for lawer_runtime::QuantizedPolicy<'_, 2, 1> {
    fn catch_acts(&self, s: &[f32; 2]) -> bool {
        self.catch().is_some_and(|c| c.acts(self.params(), s))
    }
}
