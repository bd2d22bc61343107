//! svrl-firmware: the svrl policy running from flash on a Cortex-M4F or a
//! Cortex-M0.
//!
//! Built for `thumbv7em-none-eabihf` and run under QEMU's `mps2-an386`
//! (Cortex-M4F), or for `thumbv6m-none-eabi` and run under QEMU's
//! `microbit` (nRF51, Cortex-M0); see `firmware/README.md`. The program:
//!
//! 1. loads the model embedded in flash (`include_bytes!` of the file chosen
//!    by `build.rs`, `SVRL_MODEL`, default `models/default.bin`) zero-copy
//!    with [`Model::from_bytes`] and checks it fits the world it records
//!    ([`NavWorld`] or [`MountainCar`]);
//! 2. for each policy (svrl-core's recommended rule, ε-greedy with ε = 0.1;
//!    then greedy; then the paper's rule with ε = 0.3) replays
//!    `EPISODES` episodes with [`control::replay`] from a fresh world with
//!    its default constants (`NavWorld::new(NavConfig::default())`,
//!    `MountainCar::default()`) and a fresh
//!    `SvrlRng::seed_from_u64(SEED)`, the world's default trial cap,
//!    timing every decision on the board's counter ([`FpgaCounter`] on the
//!    MPS2, [`Timer0`] on the nRF51);
//! 3. prints over semihosting, integers only, one line per policy that the
//!    host's replay must reproduce exactly
//!    (`policy=… episodes=… successes=… total_steps=… max_steps=… action_hash=…`),
//!    a `cost …` line per policy, and the RAM figures including the stack
//!    high-water mark (the stack is painted by cortex-m-rt's `paint-stack`
//!    before `main`);
//! 4. exits QEMU with success, or with failure after printing why.
//!
//! No heap and no allocator. With the feature `panic-never` the panic
//! handler calls a function that does not exist, so the release build only
//! links if no panic is reachable anywhere in the firmware. The feature
//! `policy-only` leaves out the simulated world (decisions on generated
//! observations instead of replays), to measure what a robot's firmware
//! would contain.
#![no_std]
#![no_main]

use core::ptr;

#[cfg(all(feature = "defmt-semihosting", feature = "defmt-rtt"))]
compile_error!("choose one defmt transport: `defmt-semihosting` or `defmt-rtt`");
#[cfg(all(
    feature = "defmt",
    not(any(feature = "defmt-semihosting", feature = "defmt-rtt"))
))]
compile_error!("the feature `defmt` needs a transport: `defmt-semihosting` or `defmt-rtt`");
// The global defmt logger of the chosen transport.
#[cfg(feature = "defmt-rtt")]
use defmt_rtt as _;
#[cfg(feature = "defmt-semihosting")]
use defmt_semihosting as _;

use cortex_m_rt::entry;
#[cfg(not(feature = "defmt-rtt"))]
use cortex_m_semihosting::debug;
use rand::SeedableRng;
use svrl_core::control::{self, Clock, ControlError};
use svrl_core::world::World;
use svrl_core::{Model, MountainCar, NavConfig, NavWorld, ObservationError, Policy, SvrlRng};

/// Prints one line: through defmt with the feature `defmt` (the host
/// formats), else as text over semihosting: `hprintln!`, except in the
/// `panic-never` build, where it writes to the semihosting stream directly
/// ([`raw_println`]): `hprintln!` keeps its stream in a `RefCell` whose
/// borrow check is the one panic left in the firmware. Format strings are
/// the subset both accept (`{}` of integers and `&str`); other values go
/// through [`shown!`].
macro_rules! say {
    ($($arg:tt)*) => {{
        #[cfg(feature = "defmt")]
        defmt::println!($($arg)*);
        #[cfg(all(not(feature = "defmt"), not(feature = "panic-never")))]
        cortex_m_semihosting::hprintln!($($arg)*);
        #[cfg(all(not(feature = "defmt"), feature = "panic-never"))]
        raw_println(format_args!($($arg)*));
    }};
}

/// A `Display` value for [`say!`]: itself, or with defmt formatted on the
/// chip (`defmt::Display2Format`; only error paths use it).
macro_rules! shown {
    ($e:expr) => {{
        #[cfg(feature = "defmt")]
        let v = defmt::Display2Format(&$e);
        #[cfg(not(feature = "defmt"))]
        let v = &$e;
        v
    }};
}

/// `println!` over a freshly opened semihosting stdout, without the
/// `RefCell` of `hprintln!` (used by the `panic-never` build).
#[cfg(all(not(feature = "defmt"), feature = "panic-never"))]
fn raw_println(args: core::fmt::Arguments<'_>) {
    use core::fmt::Write;
    if let Ok(mut out) = cortex_m_semihosting::hio::hstdout() {
        let _ = out.write_fmt(args);
        let _ = out.write_str("\n");
    }
}

/// Build-time replay parameters (`SEED`, `EPISODES`), written by `build.rs`.
mod config {
    include!(concat!(env!("OUT_DIR"), "/config.rs"));
}

/// Size of the embedded model file in bytes.
const MODEL_LEN: usize = include_bytes!(env!("SVRL_MODEL_PATH")).len();

/// Bytes at a 4-byte boundary: format 2 aligns the model's data blocks to 4
/// bytes from the start of the file, so the kernels read them as f32 / i16.
#[repr(C, align(4))]
struct Aligned<const N: usize>([u8; N]);

/// The model file, in flash, in its own output section `.svrl_model` (see
/// `memory.x`) so that `llvm-size` shows code and model separately.
#[unsafe(link_section = ".svrl_model")]
static MODEL: Aligned<MODEL_LEN> = Aligned(*include_bytes!(env!("SVRL_MODEL_PATH")));

/// The policies replayed, in order, with the names printed for them:
/// first svrl-core's recommended deploy rule ([`Policy::RECOMMENDED`],
/// ε-greedy with ε = 0.1), then greedy, the paper's rule (ε = 0.3) and
/// guarded greedy (radius 0).
const POLICIES: [(&str, Policy); 4] = [
    ("epsilon-greedy", Policy::RECOMMENDED),
    ("greedy", Policy::Greedy),
    (
        "paper",
        Policy::Paper {
            epsilon: Policy::PAPER_EPSILON,
        },
    ),
    ("guarded", Policy::Guarded { radius: 0.0 }),
];

/// Instructions per counter tick under `qemu -icount shift=0,sleep=off`
/// (1 instruction = 1 ns of virtual time) as a fraction: the MPS2 FPGAIO
/// counter runs at 25 MHz (40 per tick), the nRF51 TIMER0 at 16 MHz (62.5).
#[cfg(svrl_board = "mps2")]
const INSTR_PER_TICK: (u64, u64) = (40, 1);
#[cfg(svrl_board = "microbit")]
const INSTR_PER_TICK: (u64, u64) = (125, 2);
/// On the nRF52840 (64 MHz core, TIMER0 at 16 MHz): 4 cycles per tick.
#[cfg(svrl_board = "nrf52840dk")]
const INSTR_PER_TICK: (u64, u64) = (4, 1);

const _: () = assert!(
    INSTR_PER_TICK.1.is_power_of_two(),
    "the tick fraction's denominator is a power of two (a shift, not a 64-bit division)"
);

/// The decision timer of this board.
#[cfg(svrl_board = "mps2")]
type BoardClock = FpgaCounter;
#[cfg(any(svrl_board = "microbit", svrl_board = "nrf52840dk"))]
type BoardClock = Timer0;

/// The decision clock: the DWT cycle counter where the core has one and it
/// counts (a real Cortex-M4F), else the board's timer ([`BoardClock`]):
/// QEMU implements no DWT (its `CYCCNT` reads 0), and the Cortex-M0 has
/// none. [`CycleClock::units_per_tick`] converts ticks to cycles (DWT) or,
/// under QEMU's `-icount`, to instructions.
struct CycleClock {
    dwt: bool,
    last: u32,
    wraps: u32,
    board: BoardClock,
}

impl CycleClock {
    fn new() -> Self {
        let dwt = dwt_cycle_counter_runs();
        Self {
            dwt,
            last: 0,
            wraps: 0,
            board: BoardClock::new(),
        }
    }

    /// What the ticks count: `"dwt"` (core cycles) or the board's timer.
    fn source(&self) -> &'static str {
        if self.dwt {
            "dwt"
        } else if cfg!(svrl_board = "mps2") {
            "fpgaio"
        } else {
            "timer0"
        }
    }

    /// Cycles (DWT) or instructions (QEMU `-icount`) per tick, as a fraction.
    fn units_per_tick(&self) -> (u64, u64) {
        if self.dwt { (1, 1) } else { INSTR_PER_TICK }
    }

    /// Cycles or instructions in `ticks` ticks.
    fn units(&self, ticks: u64) -> u64 {
        let (num, den) = self.units_per_tick();
        ticks.saturating_mul(num) >> den.trailing_zeros()
    }
}

impl Clock for CycleClock {
    #[inline]
    fn now(&mut self) -> u64 {
        if !self.dwt {
            return self.board.now();
        }
        let v = dwt_cycles();
        if v < self.last {
            self.wraps = self.wraps.wrapping_add(1);
        }
        self.last = v;
        (u64::from(self.wraps) << 32) | u64::from(v)
    }
}

/// Enables the DWT cycle counter and reports whether it counts: the core
/// has one (`DWT_CTRL.NOCYCCNT` clear) and two reads around some work
/// differ (under QEMU both read 0).
#[cfg(not(svrl_board = "microbit"))]
fn dwt_cycle_counter_runs() -> bool {
    use cortex_m::peripheral::DWT;
    // SAFETY: the only users of DCB and DWT in this program, before any
    // other code touches them; enabling trace and the counter has no other
    // effect.
    let mut p = unsafe { cortex_m::Peripherals::steal() };
    p.DCB.enable_trace();
    if !DWT::has_cycle_counter() {
        return false;
    }
    p.DWT.enable_cycle_counter();
    let a = DWT::cycle_count();
    cortex_m::asm::delay(64);
    DWT::cycle_count() != a
}

/// The Cortex-M0 has no cycle counter.
#[cfg(svrl_board = "microbit")]
fn dwt_cycle_counter_runs() -> bool {
    false
}

#[cfg(not(svrl_board = "microbit"))]
#[inline]
fn dwt_cycles() -> u32 {
    cortex_m::peripheral::DWT::cycle_count()
}

#[cfg(svrl_board = "microbit")]
#[inline]
fn dwt_cycles() -> u32 {
    0
}

/// The MPS2 FPGAIO free-running 32-bit counter (25 MHz), extended to 64 bits.
///
/// Under `-icount shift=0,sleep=off` one tick is exactly 40 instructions; without
/// `-icount` the counter follows host time and the cost figures mean nothing.
#[cfg(svrl_board = "mps2")]
struct FpgaCounter {
    last: u32,
    wraps: u32,
}

#[cfg(svrl_board = "mps2")]
impl FpgaCounter {
    /// Address of the FPGAIO `COUNTER` register on MPS2 AN385/AN386.
    const COUNTER: usize = 0x4002_8018;

    fn read() -> u32 {
        // SAFETY: an aligned, always-readable device register of this board;
        // reading it has no side effect.
        unsafe { ptr::read_volatile(Self::COUNTER as *const u32) }
    }

    fn new() -> Self {
        Self {
            last: Self::read(),
            wraps: 0,
        }
    }
}

#[cfg(svrl_board = "mps2")]
impl Clock for FpgaCounter {
    #[inline]
    fn now(&mut self) -> u64 {
        let v = Self::read();
        if v < self.last {
            self.wraps = self.wraps.wrapping_add(1);
        }
        self.last = v;
        (u64::from(self.wraps) << 32) | u64::from(v)
    }
}

/// The nRF51's TIMER0 as a free-running 32-bit counter at 16 MHz (prescaler
/// 0), extended to 64 bits. Under `-icount shift=0,sleep=off` one tick is
/// exactly 62.5 instructions.
#[cfg(any(svrl_board = "microbit", svrl_board = "nrf52840dk"))]
struct Timer0 {
    last: u32,
    wraps: u32,
}

#[cfg(any(svrl_board = "microbit", svrl_board = "nrf52840dk"))]
impl Timer0 {
    const BASE: usize = 0x4000_8000;
    const TASKS_START: usize = 0x000;
    const TASKS_CLEAR: usize = 0x00c;
    const TASKS_CAPTURE0: usize = 0x040;
    const MODE: usize = 0x504;
    const BITMODE: usize = 0x508;
    const PRESCALER: usize = 0x510;
    const CC0: usize = 0x540;

    fn write(offset: usize, v: u32) {
        // SAFETY: an aligned register of the nRF51 TIMER0 peripheral; these
        // writes only configure, clear, start or capture that timer.
        unsafe { ptr::write_volatile((Self::BASE + offset) as *mut u32, v) }
    }

    fn read() -> u32 {
        Self::write(Self::TASKS_CAPTURE0, 1);
        // SAFETY: an aligned, always-readable register of TIMER0.
        unsafe { ptr::read_volatile((Self::BASE + Self::CC0) as *const u32) }
    }

    fn new() -> Self {
        Self::write(Self::MODE, 0); // timer
        Self::write(Self::BITMODE, 3); // 32 bit
        Self::write(Self::PRESCALER, 0); // 16 MHz
        Self::write(Self::TASKS_CLEAR, 1);
        Self::write(Self::TASKS_START, 1);
        Self {
            last: Self::read(),
            wraps: 0,
        }
    }
}

#[cfg(any(svrl_board = "microbit", svrl_board = "nrf52840dk"))]
impl Clock for Timer0 {
    #[inline]
    fn now(&mut self) -> u64 {
        let v = Self::read();
        if v < self.last {
            self.wraps = self.wraps.wrapping_add(1);
        }
        self.last = v;
        (u64::from(self.wraps) << 32) | u64::from(v)
    }
}

/// Decision-time statistics over one replay.
#[derive(Default)]
struct Stats {
    decisions: u64,
    ticks: u64,
    max_ticks: u64,
}

impl Stats {
    fn add(&mut self, ticks: u64) {
        self.decisions += 1;
        self.ticks = self.ticks.saturating_add(ticks);
        self.max_ticks = self.max_ticks.max(ticks);
    }
}

/// Mean ticks, in thousandths, between two back-to-back [`Clock::now`]
/// calls: the timing overhead included in every `decision_ticks`.
fn clock_overhead_milliticks(clock: &mut CycleClock) -> u64 {
    const N: u64 = 4096;
    let mut sum = 0u64;
    for _ in 0..N {
        let t0 = clock.now();
        let t1 = clock.now();
        sum = sum.wrapping_add(t1.wrapping_sub(t0));
    }
    sum * 1000 / N
}

/// Linker-script symbols (cortex-m-rt's `link.x`).
mod layout {
    unsafe extern "C" {
        /// Top of the stack (end of RAM).
        pub static _stack_start: u32;
        /// Lowest address the stack may use (end of `.bss`/`.uninit`).
        pub static _stack_end: u32;
        /// Start of `.data` (start of RAM).
        pub static __sdata: u32;
    }
}

/// Static RAM (`.data` + `.bss` + `.uninit`) in bytes.
fn static_ram_bytes() -> usize {
    let start = &raw const layout::__sdata as usize;
    let end = &raw const layout::_stack_end as usize;
    end.saturating_sub(start)
}

/// The deepest stack use so far and the stack region's size, in bytes.
///
/// cortex-m-rt (`paint-stack`) fills `_stack_end.._stack_start` with
/// [`cortex_m_rt::STACK_PAINT_VALUE`] before `main`. The scan goes up from
/// the bottom to the first word that is no longer paint, never above the
/// current stack pointer (everything from there up is in use).
fn stack_high_water() -> (usize, usize) {
    let top = &raw const layout::_stack_start as usize;
    let bottom = &raw const layout::_stack_end as usize;
    let sp = cortex_m::register::msp::read() as usize;
    let mut addr = bottom;
    while addr < sp {
        // SAFETY: `addr` is a word-aligned address inside the stack region,
        // below the current stack pointer: RAM that no live object occupies.
        let word = unsafe { ptr::read_volatile(addr as *const u32) };
        if word != cortex_m_rt::STACK_PAINT_VALUE {
            break;
        }
        addr += 4;
    }
    (top - addr, top - bottom)
}

#[entry]
fn main() -> ! {
    let ok = run();
    finish(ok)
}

/// Ends the program: under QEMU (and any semihosting debugger) exits with
/// success or failure; with `defmt-rtt` (a probe, no semihosting) stops at
/// a breakpoint, where `probe-rs run` ends (the last line printed, `done`
/// or `error: …`, says which).
fn finish(ok: bool) -> ! {
    #[cfg(feature = "defmt-rtt")]
    {
        let _ = ok;
        cortex_m::asm::bkpt();
    }
    #[cfg(not(feature = "defmt-rtt"))]
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    loop {
        cortex_m::asm::wfi();
    }
}

/// The whole program; `false` after printing an error.
fn run() -> bool {
    // Read the model through an opaque reference, as if it had been flashed
    // separately, so the compiler cannot specialise code for its contents.
    let bytes: &[u8] = core::hint::black_box(&MODEL.0);
    let model = match Model::from_bytes(bytes) {
        Ok(m) => m,
        Err(e) => {
            if cfg!(feature = "policy-only") {
                // No message table in the deployable image (~0.3 KiB): the
                // host's `trainer inspect` on the same file names the check.
                text_line("error: model: rejected by Model::from_bytes");
            } else {
                say!("error: model: {}", shown!(e));
            }
            return false;
        }
    };
    if cfg!(feature = "policy-only") {
        // `control::check_model`'s test without building a world (whose
        // constructor the deployable image leaves out).
        let fits = same_name(model.world(), svrl_core::model::NAVIGATION)
            && model.dim() == NavWorld::OBS_DIM
            && model.n_actions() == NavWorld::N_ACTIONS;
        if !fits {
            // Text only: the errors' messages would pull formatting in.
            text_line("error: check: model does not fit the navigation world");
            return false;
        }
        return run_policy_only(&model);
    }
    // The world the model was trained on, with its default constants.
    if model.world() == svrl_core::mountain_car::MOUNTAIN_CAR {
        replay_all(&model, || Ok(MountainCar::default()))
    } else {
        replay_all(&model, || NavWorld::new(NavConfig::default()))
    }
}

/// `a == b`, byte by byte: for names of a few bytes this loop is smaller
/// than the `memcmp` that `==` on `str` links (116 B in the deployable
/// image).
#[inline(never)]
fn same_name(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    // `black_box` keeps the loop from being turned back into `memcmp`.
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| core::hint::black_box(*x) == *y)
}

/// Prints the replay's report line, the text of [`svrl_core::ReportLine`]
/// (with defmt, the same text formatted by the host).
fn report_line(r: &svrl_core::ReplayReport, policy: Policy) {
    #[cfg(feature = "defmt")]
    defmt::println!(
        "policy={=str} episodes={=u32} successes={=u32} total_steps={=u64} max_steps={=u32} action_hash={=u64:016x}",
        policy.name(),
        r.episodes,
        r.successes,
        r.total_steps,
        r.max_steps,
        r.action_hash
    );
    #[cfg(not(feature = "defmt"))]
    say!("{}", r.line(policy));
}

/// Prints a fixed line of text.
fn text_line(s: &str) {
    #[cfg(feature = "defmt")]
    defmt::println!("{=str}", s);
    #[cfg(not(feature = "defmt"))]
    Line::new().str(s).print();
}

/// The `policy-only` result line. The sums, not the means: a mean would
/// need a 64-bit division (`__aeabi_uldivmod`, ~0.9 KiB); the scripts
/// divide.
fn policy_only_line(decisions: u64, hash: u64, sum: u64, max: u64) {
    #[cfg(feature = "defmt")]
    defmt::println!(
        "policy-only decisions={=u64} action_hash={=u64:016x} instr_sum={=u64} instr_max={=u64}",
        decisions,
        hash,
        sum,
        max
    );
    #[cfg(not(feature = "defmt"))]
    Line::new()
        .str("policy-only decisions=")
        .u64(decisions)
        .str(" action_hash=")
        .hex64(hash)
        .str(" instr_sum=")
        .u64(sum)
        .str(" instr_max=")
        .u64(max)
        .print();
}

/// The `ram` line of the `policy-only` text build.
#[cfg(not(feature = "defmt"))]
fn ram_line(static_bytes: usize, hwm: usize, region: usize) {
    Line::new()
        .str("ram static_bytes=")
        .u64(static_bytes as u64)
        .str(" stack_hwm_bytes=")
        .u64(hwm as u64)
        .str(" stack_region_bytes=")
        .u64(region as u64)
        .print();
}

#[cfg(feature = "defmt")]
fn ram_line(_: usize, _: usize, _: usize) {}

#[cfg(not(feature = "defmt"))]
/// 10^0 … 10^19: every power of ten in a `u64`.
const POWERS_OF_TEN: [u64; 20] = {
    let mut t = [1u64; 20];
    let mut i = 1;
    while i < 20 {
        t[i] = t[i - 1] * 10;
        i += 1;
    }
    t
};

/// One line of text for semihosting, built without `core::fmt`: strings,
/// decimal and hexadecimal integers into a fixed buffer (a longer line is
/// cut), written with one `SYS_WRITE`. The `policy-only` build reports
/// through it, so that its footprint holds no formatting machinery.
#[cfg(not(feature = "defmt"))]
struct Line {
    buf: [u8; 120],
    len: usize,
}

#[cfg(not(feature = "defmt"))]
impl Line {
    #[inline(never)]
    fn new() -> Self {
        Self {
            buf: [0; 120],
            len: 0,
        }
    }

    fn byte(&mut self, b: u8) -> &mut Self {
        if let Some(slot) = self.buf.get_mut(self.len) {
            *slot = b;
            self.len += 1;
        }
        self
    }

    #[inline(never)]
    fn str(&mut self, s: &str) -> &mut Self {
        for &b in s.as_bytes() {
            self.byte(b);
        }
        self
    }

    /// `v` in decimal, by subtracting powers of ten (no 64-bit division,
    /// which would link `__aeabi_uldivmod`, ~0.9 KiB).
    fn u64(&mut self, mut v: u64) -> &mut Self {
        let mut started = false;
        for &p in POWERS_OF_TEN.iter().rev() {
            let mut d = 0u8;
            while v >= p {
                v -= p;
                d += 1;
            }
            if d > 0 || started || p == 1 {
                self.byte(b'0' + d);
                started = true;
            }
        }
        self
    }

    /// `v` as 16 lowercase hexadecimal digits.
    #[inline(never)]
    fn hex64(&mut self, v: u64) -> &mut Self {
        for i in (0..16).rev() {
            let nibble = ((v >> (4 * i)) & 0xf) as u8;
            self.byte(if nibble < 10 {
                b'0' + nibble
            } else {
                b'a' + nibble - 10
            });
        }
        self
    }

    #[inline(never)]
    fn print(&mut self) {
        self.byte(b'\n');
        if let Ok(mut out) = cortex_m_semihosting::hio::hstdout() {
            let _ = out.write_all(self.buf.get(..self.len).unwrap_or(&[]));
        }
    }
}

/// Replays every policy in [`POLICIES`], each in a fresh world from
/// `new_world`, and prints the report, cost and RAM lines; `false` after
/// printing an error.
fn replay_all<W: World>(
    model: &Model<'_>,
    new_world: impl Fn() -> Result<W, svrl_core::world::ConfigError>,
) -> bool {
    let world = match new_world() {
        Ok(w) => w,
        Err(e) => {
            say!("error: world: {}", shown!(e));
            return false;
        }
    };
    if let Err(e) = control::check_model(&world, model) {
        report_control_error("check", &e);
        return false;
    }
    let cap = world.trial_cap();
    // Opaque, like settings read at run time: a constant episode count would
    // let the compiler unroll the episode loop and distort the code size.
    let seed = core::hint::black_box(config::SEED);
    let episodes = core::hint::black_box(config::EPISODES);
    say!(
        "svrl-firmware model_bytes={} encoding={} layout={} world={} support_vectors={} actions={} seed={} episodes={} cap={}",
        MODEL_LEN,
        model.encoding().name(),
        model.layout().name(),
        model.world(),
        model.distinct_support_vectors(),
        model.n_actions(),
        seed,
        episodes,
        cap
    );
    let mut clock = CycleClock::new();
    let overhead = clock_overhead_milliticks(&mut clock);
    let (num, den) = clock.units_per_tick();
    say!(
        "clock source={} overhead_milliticks={} units_per_tick={}/{} unit={}",
        clock.source(),
        overhead,
        num,
        den,
        if clock.source() == "dwt" {
            "cycles"
        } else {
            "instructions under qemu -icount"
        }
    );
    if !kernel_self_test(model, seed) {
        return false;
    }
    for (name, policy) in POLICIES {
        let mut world = match new_world() {
            Ok(w) => w,
            Err(e) => {
                say!("error: world: {}", shown!(e));
                return false;
            }
        };
        let mut rng = SvrlRng::seed_from_u64(seed);
        let mut stats = Stats::default();
        let report = control::replay(
            &mut world,
            Some(model),
            policy,
            &mut rng,
            &mut clock,
            episodes,
            cap,
            |_, rec, _| stats.add(rec.decision_ticks),
        );
        let r = match report {
            Ok(r) => r,
            Err(e) => {
                report_control_error(name, &e);
                return false;
            }
        };
        report_line(&r, policy);
        let mean_instr = clock
            .units(stats.ticks)
            .checked_div(stats.decisions)
            .unwrap_or(0);
        say!(
            "cost policy={} decisions={} ticks_sum={} ticks_max={} instr_mean={} instr_max={}",
            name,
            stats.decisions,
            stats.ticks,
            stats.max_ticks,
            mean_instr,
            clock.units(stats.max_ticks)
        );
    }
    report_ram_and_finish()
}

/// Number of observations of [`kernel_self_test`].
const SELF_TEST_OBSERVATIONS: u32 = 256;

/// On the Cortex-M4F, the lane-major f32 decision function (and a
/// shared-basis model's lane sums) run a Thumb-2 routine; this compares it,
/// bit for bit, with the portable code of `svrl_core::kernel` for every
/// action on [`SELF_TEST_OBSERVATIONS`]
/// observations drawn from the task's ranges, and prints `selftest …`.
/// `false` (after printing) on any difference. Other encodings, dimensions
/// and targets run the portable code only and skip the test.
fn kernel_self_test(model: &Model<'_>, seed: u64) -> bool {
    use core::f32::consts::PI;
    use svrl_core::rng::uniform_f32;
    let mut rng = SvrlRng::seed_from_u64(seed ^ 0x5e1f);
    let (mut checked, mut mismatches) = (0u32, 0u32);
    // The Thumb-2 routine is the 4-D one; other dimensions run the portable
    // code only.
    if cfg!(target_abi = "eabihf") && model.dim() == 4 {
        for _ in 0..SELF_TEST_OBSERVATIONS {
            let x = [
                uniform_f32(&mut rng, 0.0, 4.0),
                uniform_f32(&mut rng, -PI, PI),
                uniform_f32(&mut rng, 0.0, 4.0),
                uniform_f32(&mut rng, -PI, PI),
            ];
            // A shared-basis model: every action's lane sums from the
            // Thumb-2 routine (4 actions) against the portable loop.
            if let Some(b) = model.shared_basis()
                && let Some(rows) = b.lane_major_rows()
            {
                let (n, a, g) = (b.n_sv(), model.n_actions(), b.gamma());
                let chip = svrl_core::kernel::shared_lane_sums(rows, n, a, g, &x);
                let portable = svrl_core::kernel::shared_lane_sums_portable(rows, n, a, g, &x);
                for (c, p) in chip.iter().zip(&portable).take(a) {
                    checked += 1;
                    let same = c.iter().zip(p).all(|(c, p)| c.to_bits() == p.to_bits());
                    mismatches += u32::from(!same);
                }
            }
            for a in model.actions() {
                let Some(rows) = a.lane_major_rows() else {
                    continue;
                };
                let (g, b) = (a.gamma(), a.bias());
                let chip = svrl_core::kernel::decision_lane_major(rows, a.n_sv(), g, b, &x);
                let portable = svrl_core::kernel::decision_lane_major_portable(rows, g, b, &x);
                checked += 1;
                mismatches += u32::from(chip.to_bits() != portable.to_bits());
            }
        }
    }
    say!(
        "selftest kernel decisions={} mismatches={}",
        checked,
        mismatches
    );
    mismatches == 0
}

/// The `policy-only` build: no world simulation (no trigonometry), only
/// model loading, decisions and reporting, to measure the footprint of what
/// a robot's firmware would contain. Decides on `EPISODES × 100`
/// observations drawn uniformly from the task's ranges (d ∈ [0, 4), angles in
/// [−π, π)), alternating svrl-core's recommended rule
/// ([`Policy::RECOMMENDED`], ε-greedy with ε = 0.1, whose code holds the
/// greedy argmax) with the paper's (ε = 0.3), so that the footprint holds
/// every rule's code, and prints the action hash, the decision cost and the
/// stack high-water mark.
fn run_policy_only(model: &Model<'_>) -> bool {
    use svrl_core::control::ActionHash;
    let seed = core::hint::black_box(config::SEED);
    let n = core::hint::black_box(config::EPISODES).saturating_mul(100);
    let mut rng = SvrlRng::seed_from_u64(seed);
    let mut clock = CycleClock::new();
    let mut hash = ActionHash::new();
    let mut stats = Stats::default();
    for i in 0..n {
        let obs = random_observation(&mut rng);
        let policy = if i % 2 == 0 {
            Policy::RECOMMENDED
        } else {
            Policy::Paper {
                epsilon: Policy::PAPER_EPSILON,
            }
        };
        let t0 = clock.now();
        let d = svrl_core::policy::select(policy, Some(model), model.n_actions(), &obs, &mut rng);
        stats.add(clock.now().wrapping_sub(t0));
        match d {
            Ok(d) => hash.push(d.action),
            Err(_) => {
                text_line("error: invalid observation");
                return false;
            }
        }
    }
    // The sums, not the means: a mean would need a 64-bit division
    // (`__aeabi_uldivmod`, ~0.9 KiB); the scripts divide.
    policy_only_line(
        stats.decisions,
        hash.value(),
        clock.units(stats.ticks),
        clock.units(stats.max_ticks),
    );
    report_ram_and_finish()
}

/// An observation drawn uniformly from the task's ranges, components in
/// order: d ∈ [0, 4), angle ∈ [−π, π), d, angle. One loop, not inlined: the
/// generator's step appears once in the image.
#[inline(never)]
fn random_observation(rng: &mut SvrlRng) -> [f32; 4] {
    use core::f32::consts::PI;
    const RANGES: [(f32, f32); 4] = [(0.0, 4.0), (-PI, PI), (0.0, 4.0), (-PI, PI)];
    let mut obs = [0.0; 4];
    for (o, (lo, hi)) in obs.iter_mut().zip(RANGES) {
        *o = svrl_core::rng::uniform_f32(rng, lo, hi);
    }
    obs
}

/// Prints the RAM figures (static data and the stack high-water mark) and
/// the closing `done` line; returns success.
fn report_ram_and_finish() -> bool {
    let (hwm, region) = stack_high_water();
    if cfg!(all(feature = "policy-only", not(feature = "defmt"))) {
        ram_line(static_ram_bytes(), hwm, region);
        text_line("done");
        return true;
    }
    say!(
        "ram static_bytes={} stack_hwm_bytes={} stack_region_bytes={}",
        static_ram_bytes(),
        hwm,
        region
    );
    say!("done");
    true
}

/// Prints why the model check (`what` = "check") or a replay (`what` = the
/// policy's name) failed. Integers only: the errors' `Display` would
/// print an f32 (the offending observation component), which alone pulls
/// ~12 KiB of float formatting into flash.
fn report_control_error(what: &str, e: &ControlError) {
    match e {
        ControlError::Observation(ObservationError::WrongLength { found, expected }) => say!(
            "error: {}: invalid observation: {} components, the model expects {}",
            what,
            found,
            expected
        ),
        ControlError::Observation(ObservationError::NotFinite { index }) => say!(
            "error: {}: invalid observation: component {} is NaN or infinite",
            what,
            index
        ),
        ControlError::Observation(ObservationError::OutOfRange { index, .. }) => say!(
            "error: {}: invalid observation: component {} is out of range",
            what,
            index
        ),
        ControlError::World(w) => say!("error: {}: {}", what, shown!(w)),
        ControlError::ModelMismatch {
            model_dim,
            world_dim,
            model_actions,
            world_actions,
        } => say!(
            "error: {}: model does not fit the world: model has dimension {} and {} actions, the world {} and {}",
            what,
            model_dim,
            model_actions,
            world_dim,
            world_actions
        ),
        _ => say!("error: {}: control loop error", what),
    }
}

/// Prints the panic (over semihosting without the `hprintln!` stream,
/// which may be the thing that panicked; or through defmt) and ends the
/// program with failure ([`finish`]).
#[cfg(not(feature = "panic-never"))]
#[panic_handler]
fn panic(info: &core::panic::PanicInfo<'_>) -> ! {
    // The location only: formatting the message on the chip would link
    // `core::fmt`.
    #[cfg(feature = "defmt")]
    match info.location() {
        Some(l) => defmt::println!("panic: at {=str}:{=u32}", l.file(), l.line()),
        None => defmt::println!("panic"),
    }
    #[cfg(not(feature = "defmt"))]
    {
        use core::fmt::Write;
        if let Ok(mut out) = cortex_m_semihosting::hio::hstdout() {
            let _ = writeln!(out, "panic: {info}");
        }
    }
    finish(false)
}

/// Link-time panic freedom: this symbol is defined nowhere, so the release
/// build fails to link if any call to the panic handler survives.
#[cfg(feature = "panic-never")]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    unsafe extern "C" {
        fn svrl_firmware_panic_is_reachable() -> !;
    }
    // SAFETY: never executed; the link fails if this is reachable.
    unsafe { svrl_firmware_panic_is_reachable() }
}
