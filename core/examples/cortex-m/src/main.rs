//! The svrl policy in your own firmware: a template for a Cortex-M4F.
//!
//! Once per control period (SysTick, [`CONTROL_HZ`]): read the sensor,
//! select an action with svrl-core's policy, drive the actuator. The model
//! file is `include_bytes!` in flash and loaded zero-copy by
//! [`Model::from_bytes`], which runs every check of the format once at boot;
//! after that a decision can only fail on an invalid observation (NaN, ±∞,
//! out of range), and the loop then stops the motors instead of acting.
//!
//! What is yours to replace is marked **board**: the [`Sensor`] and
//! [`Actuator`] implementations, the clock, `memory.x`. On QEMU's
//! `mps2-an386`, where this runs in CI, the sensor plays back observations
//! recorded from real episodes (`observations.csv`, from `firmware-sim
//! replay --trace`) and the actuator shows the action on the board's user
//! LEDs. At the end the program prints the FNV-1a hash of its actions, which
//! `firmware-sim replay --model MODEL --observations observations.csv
//! --seed 1 --json` reports as `action_hash` on the host: the parity check.
//!
//! The deploy rule is svrl-core's recommended one, [`Policy::RECOMMENDED`]
//! (ε-greedy with ε = 0.1: 100 % success where greedy gets caught in loops,
//! see the repository's `docs/results/ablation.md`), also `firmware-sim`'s
//! default; build with `SVRL_POLICY=greedy` or `SVRL_POLICY=paper` for the
//! others.
//!
//! No heap, no `core::fmt` (it prints integers with a few lines of its own,
//! so the image stays small); with the feature `size-floor` nothing is
//! printed at all, which measures what the policy itself costs in flash.
#![no_std]
#![no_main]

use core::ptr;

use cortex_m::peripheral::SYST;
use cortex_m::peripheral::syst::SystClkSource;
use cortex_m_rt::{entry, exception};
use cortex_m_semihosting::debug;
use rand::SeedableRng;
use svrl_core::control::ActionHash;
use svrl_core::policy::{self, Policy};
use svrl_core::{Model, ModelError, SvrlRng};

/// Seed, policy and the recorded observations, written by `build.rs`.
mod config {
    use super::Policy;
    include!(concat!(env!("OUT_DIR"), "/config.rs"));
}

/// Size of the model file.
const MODEL_LEN: usize = include_bytes!(env!("SVRL_MODEL_PATH")).len();
/// The model file, in flash.
static MODEL: [u8; MODEL_LEN] = *include_bytes!(env!("SVRL_MODEL_PATH"));

/// Control rate in Hz.
const CONTROL_HZ: u32 = 50;
/// **board**: the core clock that SysTick counts (MPS2-AN386: 25 MHz).
const CORE_HZ: u32 = 25_000_000;

/// Where the robot's observation comes from: `(d1, θ1, d2, θ2)`, the
/// distance and relative angle to the goal and to the obstacle.
pub trait Sensor {
    /// The observation for this control period (`None`: no more, stop).
    fn read(&mut self) -> Option<[f32; 4]>;
}

/// What the action drives: 0 advance, 1 retreat, 2 turn left, 3 turn right.
pub trait Actuator {
    /// Carries out `action` for this control period.
    fn drive(&mut self, action: usize);
    /// Stops the robot (on a sensor fault).
    fn stop(&mut self);
}

/// **board** stand-in: plays back observations recorded from real episodes.
struct RecordedSensor {
    rows: &'static [[f32; 4]],
    next: usize,
}

impl Sensor for RecordedSensor {
    fn read(&mut self) -> Option<[f32; 4]> {
        let row = self.rows.get(self.next).copied();
        self.next += 1;
        row
    }
}

/// **board** stand-in: the action's two bits on the MPS2 user LEDs (FPGAIO
/// `LED0` register); stopped, the LEDs are off and the stop is counted.
struct LedActuator {
    stops: u32,
}

impl LedActuator {
    const LED0: usize = 0x4002_8000;

    fn set(bits: u32) {
        // SAFETY: the FPGAIO LED register of this board: an aligned,
        // always-writable device register with no other effect.
        unsafe { ptr::write_volatile(Self::LED0 as *mut u32, bits & 0b11) }
    }
}

impl Actuator for LedActuator {
    fn drive(&mut self, action: usize) {
        Self::set(action as u32);
    }
    fn stop(&mut self) {
        Self::set(0);
        self.stops += 1;
    }
}

/// The control period: SysTick reloading every `CORE_HZ / CONTROL_HZ`
/// core-clock ticks; the core sleeps in between. (On QEMU with `-icount
/// sleep=off` the sleep takes no host time.)
struct Ticker {
    syst: SYST,
    reload: u32,
    /// The current period had already begun when the last decision ended.
    late: bool,
}

impl Ticker {
    fn new(mut syst: SYST, hz: u32) -> Self {
        let reload = CORE_HZ / hz - 1;
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(reload);
        syst.clear_current();
        syst.enable_interrupt();
        syst.enable_counter();
        Ticker {
            syst,
            reload,
            late: false,
        }
    }

    /// Sleeps (`wfi`) until the next control period begins.
    fn wait(&mut self) {
        if core::mem::take(&mut self.late) {
            return;
        }
        loop {
            // With interrupts masked, the check and the sleep cannot miss
            // the SysTick interrupt between them: `wfi` still wakes on it,
            // and it runs once they are unmasked.
            cortex_m::interrupt::disable();
            let wrapped = self.syst.has_wrapped();
            if !wrapped {
                cortex_m::asm::wfi();
            }
            // SAFETY: nothing here relies on interrupts staying masked.
            unsafe { cortex_m::interrupt::enable() };
            if wrapped {
                return;
            }
        }
    }

    /// Core-clock ticks since the current period began.
    fn elapsed(&self) -> u32 {
        self.reload - SYST::get_current()
    }

    /// Core-clock ticks since `t0` (an [`Ticker::elapsed`] reading), modulo
    /// the period: the counter can read 0 (elapsed = a whole period) at the
    /// instant it wraps, before it reloads.
    fn since(&self, t0: u32) -> u32 {
        let period = self.reload + 1;
        (self.elapsed() + period - t0) % period
    }

    /// Whether the period ended while the decision ran (a missed deadline).
    fn overran(&mut self) -> bool {
        self.late = self.syst.has_wrapped();
        self.late
    }
}

/// The SysTick interrupt only wakes the core from `wfi` ([`Ticker::wait`]).
#[exception]
fn SysTick() {}

#[entry]
fn main() -> ! {
    let ok = run();
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    loop {
        cortex_m::asm::wfi();
    }
}

/// The firmware; `false` after printing why it failed.
fn run() -> bool {
    // An opaque reference, as if the model had been flashed on its own: the
    // compiler cannot specialise the code for its contents.
    let model = match Model::from_bytes(core::hint::black_box(&MODEL)) {
        Ok(m) => m,
        Err(e) => {
            Line::new().s("error: model: ").s(model_error(&e)).send();
            return false;
        }
    };
    if model.dim() != 4 || model.n_actions() != 4 {
        Line::new()
            .s("error: the model is not for the navigation task (dimension 4, 4 actions)")
            .send();
        return false;
    }
    let Some(cp) = cortex_m::Peripherals::take() else {
        return false;
    };
    let mut rng = SvrlRng::seed_from_u64(config::SEED);
    let mut sensor = RecordedSensor {
        rows: &config::OBSERVATIONS,
        next: 0,
    };
    let mut motors = LedActuator { stops: 0 };
    let mut ticker = Ticker::new(cp.SYST, CONTROL_HZ);
    let mut hash = ActionHash::new();
    let (mut steps, mut worst, mut missed) = (0u32, 0u32, 0u32);

    while let Some(obs) = sensor.read() {
        ticker.wait();
        let t0 = ticker.elapsed();
        match policy::select(config::POLICY, Some(&model), 4, &obs, &mut rng) {
            Ok(d) => {
                motors.drive(d.action);
                hash.push(d.action);
            }
            // A broken sensor: stop, never act on it.
            Err(_) => motors.stop(),
        }
        if ticker.overran() {
            missed += 1;
        } else {
            worst = worst.max(ticker.since(t0));
        }
        steps += 1;
    }

    if cfg!(feature = "size-floor") {
        return motors.stops == 0;
    }
    Line::new()
        .s("policy=")
        .s(config::POLICY.name())
        .s(" seed=")
        .u(config::SEED)
        .s(" rows=")
        .u(steps.into())
        .s(" action_hash=")
        .hex(hash.value())
        .send();
    Line::new()
        .s("timing control_hz=")
        .u(CONTROL_HZ.into())
        .s(" period_ticks=")
        .u((ticker.reload + 1).into())
        .s(" decision_ticks_max=")
        .u(worst.into())
        .s(" deadline_misses=")
        .u(missed.into())
        .s(" sensor_faults=")
        .u(motors.stops.into())
        .send();
    motors.stops == 0
}

/// The kind of a model error, as a static string (its `Display` would pull
/// in `core::fmt`).
fn model_error(e: &ModelError) -> &'static str {
    match e {
        ModelError::TooShort { .. } => "too short",
        ModelError::BadMagic => "not an svrl model",
        ModelError::UnsupportedVersion { .. } => "unsupported format version",
        ModelError::LengthMismatch { .. } => "length mismatch (truncated?)",
        ModelError::CrcMismatch { .. } => "CRC mismatch (corrupt)",
        _ => "rejected by the loader",
    }
}

/// One line of output over semihosting, integers only (no `core::fmt`).
struct Line {
    buf: [u8; 160],
    len: usize,
}

impl Line {
    fn new() -> Self {
        Line {
            buf: [0; 160],
            len: 0,
        }
    }

    fn s(mut self, s: &str) -> Self {
        for &b in s.as_bytes() {
            if let Some(slot) = self.buf.get_mut(self.len) {
                *slot = b;
                self.len += 1;
            }
        }
        self
    }

    fn u(self, mut v: u64) -> Self {
        let mut digits = [0u8; 20];
        let mut i = digits.len();
        loop {
            i -= 1;
            digits[i] = b'0' + (v % 10) as u8;
            v /= 10;
            if v == 0 {
                break;
            }
        }
        self.s(core::str::from_utf8(&digits[i..]).unwrap_or("?"))
    }

    fn hex(self, v: u64) -> Self {
        let mut digits = [0u8; 16];
        for (i, d) in digits.iter_mut().enumerate() {
            *d = b"0123456789abcdef"[((v >> (60 - 4 * i)) & 0xf) as usize];
        }
        self.s(core::str::from_utf8(&digits).unwrap_or("?"))
    }

    fn send(self) {
        #[cfg(not(feature = "size-floor"))]
        if let Ok(mut out) = cortex_m_semihosting::hio::hstdout() {
            let line = self.buf.get(..self.len).unwrap_or(&[]);
            let _ = out.write_all(line);
            let _ = out.write_all(b"\n");
        }
    }
}

/// A panic (none is reachable in svrl-core) ends the run with failure.
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}
