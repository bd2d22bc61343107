//! The task's world: the paper's point-robot navigation (SPEC §1, paper §5.1),
//! in f32 with `libm`, behind the small [`World`] trait so that other tasks can
//! be added later and the control loop stays task-agnostic.
//!
//! The robot is a point with a position and a heading in a 4 × 4 arena. It
//! observes `(d1, θ1, d2, θ2)`: distance and relative angle to the goal centre
//! and to the obstacle centre. Every constant of the task is a field of
//! [`NavConfig`], whose [`Default`] is the SPEC's value.

use core::f32::consts::{PI, TAU};
use core::fmt;

use rand::Rng;

use crate::MAX_DIM;
use crate::rng::{uniform_f32, unit_f32};

/// A task the control loop can drive.
///
/// The observation dimension and the action count are properties of the
/// value, not of the type, so that a world whose shape is only known at run
/// time (an external simulator on the host) is a `World` too.
pub trait World {
    /// What the agent observes: a fixed-size float vector of
    /// [`World::obs_dim`] components.
    type Obs: AsRef<[f32]> + Copy + fmt::Debug + PartialEq;

    /// The world's name, as recorded in a model file (e.g. `"navigation"`).
    fn name(&self) -> &str;

    /// Dimension of [`World::Obs`] (at most [`crate::MAX_DIM`]).
    fn obs_dim(&self) -> usize;

    /// Number of discrete actions; actions are `0..n_actions()`.
    fn n_actions(&self) -> usize;

    /// Short name of observation component `i` (`None` past the dimension).
    fn observation_name(&self, i: usize) -> Option<&str>;

    /// Short name of action `k` (`None` past the action count).
    fn action_name(&self, k: usize) -> Option<&str>;

    /// The range component `i` of an observation lies in, if the world
    /// declares one (baselines lay their grids over it).
    fn observation_bounds(&self, i: usize) -> Option<Bounds>;

    /// Steps after which a trial that has not reached the goal ends.
    fn trial_cap(&self) -> u32;

    /// Puts the agent at a fresh start state and returns what it observes.
    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<Self::Obs, WorldError>;

    /// The current observation.
    fn observe(&self) -> Self::Obs;

    /// Performs `action` and returns what happened. `rng` is used only when
    /// the task re-draws a start state (the robot left the arena).
    fn step<R: Rng + ?Sized>(
        &mut self,
        action: usize,
        rng: &mut R,
    ) -> Result<StepOutcome<Self::Obs>, WorldError>;

    /// Whether an observation is a goal state (a function of the observation).
    fn is_goal(&self, obs: &Self::Obs) -> bool;
}

/// The reward of every step of a goal-reaching task (the built-in worlds):
/// the return of an episode is minus its length, so maximizing it is
/// reaching the goal in the fewest steps.
pub const STEP_REWARD: f32 = -1.0;

/// The range of one observation component.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Lower end.
    pub low: f32,
    /// Upper end.
    pub high: f32,
    /// The component is an angle, periodic with period `high − low`.
    pub periodic: bool,
}

/// An observation of run-time dimension: up to [`MAX_DIM`] components
/// stored inline (`Copy`, no allocation). Components past the dimension
/// are zero and take no part in comparisons. [`Default`] is the empty one.
#[derive(Clone, Copy, Default)]
pub struct Observation {
    values: [f32; MAX_DIM],
    len: u8,
}

impl Observation {
    /// The observation with these components, or `None` if there are more
    /// than [`MAX_DIM`].
    pub fn from_slice(values: &[f32]) -> Option<Self> {
        let mut o = Self {
            values: [0.0; MAX_DIM],
            len: u8::try_from(values.len()).ok()?,
        };
        o.values.get_mut(..values.len())?.copy_from_slice(values);
        Some(o)
    }

    /// The components.
    pub fn as_slice(&self) -> &[f32] {
        self.values.get(..usize::from(self.len)).unwrap_or(&[])
    }

    /// The components, mutably.
    pub fn as_mut_slice(&mut self) -> &mut [f32] {
        self.values
            .get_mut(..usize::from(self.len))
            .unwrap_or(&mut [])
    }
}

impl<const N: usize> From<[f32; N]> for Observation {
    /// The array's components (an array longer than [`MAX_DIM`] is cut to
    /// its first [`MAX_DIM`]).
    fn from(a: [f32; N]) -> Self {
        let n = N.min(MAX_DIM);
        Self::from_slice(a.get(..n).unwrap_or(&[])).unwrap_or(Self {
            values: [0.0; MAX_DIM],
            len: 0,
        })
    }
}

impl AsRef<[f32]> for Observation {
    fn as_ref(&self) -> &[f32] {
        self.as_slice()
    }
}

impl core::ops::Deref for Observation {
    type Target = [f32];
    fn deref(&self) -> &[f32] {
        self.as_slice()
    }
}

impl core::ops::DerefMut for Observation {
    fn deref_mut(&mut self) -> &mut [f32] {
        self.as_mut_slice()
    }
}

impl PartialEq for Observation {
    fn eq(&self, other: &Self) -> bool {
        self.as_slice() == other.as_slice()
    }
}

impl fmt::Debug for Observation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.as_slice().fmt(f)
    }
}

/// The result of one [`World::step`], in Gymnasium's terms: the next
/// observation, the reward, and whether the episode ended in a terminal
/// state (`terminated`: the goal, or a failure such as a fallen pole; no
/// value beyond it) or was cut without one (`truncated`: a time limit; the
/// value beyond it is bootstrapped). A goal-reaching task is the special
/// case reward −1 per step, terminated at the goal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome<O> {
    /// Observation after the action (after a reset: at the new start).
    pub observation: O,
    /// The reward of this step (finite).
    pub reward: f32,
    /// The state after the action is terminal (the goal or a failure).
    pub terminated: bool,
    /// The world cut the episode here without a terminal state.
    pub truncated: bool,
    /// The state after the action is a goal state (then `terminated` too).
    pub goal: bool,
    /// The move was blocked by the obstacle (position unchanged).
    pub collided: bool,
    /// The move left the arena and the robot was put back at a fresh start.
    pub reset: bool,
}

/// Errors of a world step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum WorldError {
    /// The action index is not one of the task's actions.
    InvalidAction {
        /// The index given.
        action: usize,
        /// The number of actions of the task.
        n_actions: usize,
    },
    /// A world outside this program (an external simulator) failed; the
    /// host that drives it keeps the details beside this error.
    External,
}

impl fmt::Display for WorldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidAction { action, n_actions } => write!(
                f,
                "action {action} is not valid: the task has actions 0..{n_actions}"
            ),
            Self::External => f.write_str("the external world failed"),
        }
    }
}

impl core::error::Error for WorldError {}

/// How the heading is chosen at a (re)start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StartHeading {
    /// Uniform in (−π, π] (the SPEC's choice).
    Random,
    /// Always this heading, in radians (e.g. north = π/2).
    Fixed(f32),
}

/// The navigation task's constants. [`Default`] gives the SPEC §1 values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavConfig {
    /// Arena lower bound for x and y (−2.0).
    pub arena_min: f32,
    /// Arena upper bound for x and y (2.0).
    pub arena_max: f32,
    /// Goal centre (0.0, 0.8).
    pub goal: [f32; 2],
    /// Goal radius (0.1); a state is goal when `d1 ≤ goal_radius`.
    pub goal_radius: f32,
    /// Obstacle centre (0.0, 0.0).
    pub obstacle: [f32; 2],
    /// Obstacle radius (0.4).
    pub obstacle_radius: f32,
    /// Start x is uniform in `[start_x_min, start_x_max)` (−0.5, 0.5).
    pub start_x_min: f32,
    /// See `start_x_min`.
    pub start_x_max: f32,
    /// Start y (−0.7).
    pub start_y: f32,
    /// Start heading rule (random, the SPEC's choice).
    pub start_heading: StartHeading,
    /// Length of an advance/retreat (0.1, SPEC choice; the paper's text says 1.0).
    pub step: f32,
    /// Rotation of a turn in radians (0.2π).
    pub turn: f32,
    /// Trial cap in steps (3000, SPEC choice).
    pub trial_cap: u32,
}

impl Default for NavConfig {
    fn default() -> Self {
        Self {
            arena_min: -2.0,
            arena_max: 2.0,
            goal: [0.0, 0.8],
            goal_radius: 0.1,
            obstacle: [0.0, 0.0],
            obstacle_radius: 0.4,
            start_x_min: -0.5,
            start_x_max: 0.5,
            start_y: -0.7,
            start_heading: StartHeading::Random,
            step: 0.1,
            turn: 0.2 * PI,
            trial_cap: 3000,
        }
    }
}

/// A [`NavConfig`] field that is out of range.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ConfigError {
    /// A value is NaN or infinite.
    NotFinite {
        /// The field.
        field: &'static str,
    },
    /// A value that must be positive is not.
    NotPositive {
        /// The field.
        field: &'static str,
    },
    /// The arena, start range or start point is inconsistent.
    Geometry {
        /// What is wrong.
        what: &'static str,
    },
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotFinite { field } => write!(f, "world parameter `{field}` must be finite"),
            Self::NotPositive { field } => {
                write!(f, "world parameter `{field}` must be greater than 0")
            }
            Self::Geometry { what } => write!(f, "world geometry: {what}"),
        }
    }
}

impl core::error::Error for ConfigError {}

impl NavConfig {
    /// Checks every field; [`NavWorld::new`] calls this.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let heading = match self.start_heading {
            StartHeading::Random => 0.0,
            StartHeading::Fixed(h) => h,
        };
        let finite: [(&'static str, f32); 14] = [
            ("arena_min", self.arena_min),
            ("arena_max", self.arena_max),
            ("goal.x", self.goal[0]),
            ("goal.y", self.goal[1]),
            ("goal_radius", self.goal_radius),
            ("obstacle.x", self.obstacle[0]),
            ("obstacle.y", self.obstacle[1]),
            ("obstacle_radius", self.obstacle_radius),
            ("start_x_min", self.start_x_min),
            ("start_x_max", self.start_x_max),
            ("start_y", self.start_y),
            ("start_heading", heading),
            ("step", self.step),
            ("turn", self.turn),
        ];
        for (field, v) in finite {
            if !v.is_finite() {
                return Err(ConfigError::NotFinite { field });
            }
        }
        for (field, v) in [
            ("goal_radius", self.goal_radius),
            ("step", self.step),
            ("obstacle_radius", self.obstacle_radius),
        ] {
            if v <= 0.0 {
                return Err(ConfigError::NotPositive { field });
            }
        }
        if self.trial_cap == 0 {
            return Err(ConfigError::NotPositive { field: "trial_cap" });
        }
        if self.arena_min >= self.arena_max {
            return Err(ConfigError::Geometry {
                what: "arena_min must be below arena_max",
            });
        }
        if self.start_x_min > self.start_x_max {
            return Err(ConfigError::Geometry {
                what: "start_x_min must not exceed start_x_max",
            });
        }
        let inside = |v: f32| v >= self.arena_min && v <= self.arena_max;
        if !(inside(self.start_x_min) && inside(self.start_x_max) && inside(self.start_y)) {
            return Err(ConfigError::Geometry {
                what: "the start range must lie inside the arena",
            });
        }
        // The start segment must stay clear of the obstacle disk, or a robot
        // started there could never move.
        let [cx, cy] = self.obstacle;
        // (`f32::clamp` would carry a panic path for min > max.)
        let nearest_x = cx.max(self.start_x_min).min(self.start_x_max);
        let (dx, dy) = (nearest_x - cx, self.start_y - cy);
        if dx * dx + dy * dy <= self.obstacle_radius * self.obstacle_radius {
            return Err(ConfigError::Geometry {
                what: "the start range must lie outside the obstacle",
            });
        }
        Ok(())
    }
}

/// Position and heading of the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// x position.
    pub x: f32,
    /// y position.
    pub y: f32,
    /// Heading in radians, in (−π, π].
    pub heading: f32,
}

/// The navigation actions of the paper (index = `as usize`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum NavAction {
    /// a1: move `step` along the heading.
    Advance = 0,
    /// a2: move `step` against the heading.
    Retreat = 1,
    /// a3: rotate the heading by +turn (left).
    Left = 2,
    /// a4: rotate the heading by −turn (right).
    Right = 3,
}

impl NavAction {
    /// All actions in index order.
    pub const ALL: [NavAction; 4] = [Self::Advance, Self::Retreat, Self::Left, Self::Right];

    /// The action with this index, if any.
    pub fn from_index(i: usize) -> Option<Self> {
        Self::ALL.get(i).copied()
    }

    /// A short lowercase name (`advance`, `retreat`, `left`, `right`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Advance => "advance",
            Self::Retreat => "retreat",
            Self::Left => "left",
            Self::Right => "right",
        }
    }
}

/// Wraps an angle into (−π, π].
///
/// Every angle of the task (a heading plus a turn, a bearing minus a heading)
/// is within (−3π, 3π), so one conditional correction suffices and no loop can
/// run away on a bad value. A finite angle beyond that (a fixed start heading
/// or a pose given as, say, 10 rad) is first reduced exactly by `remainderf`,
/// so it is not clamped to π.
#[inline]
pub fn wrap_angle(a: f32) -> f32 {
    let a = if libm::fabsf(a) > 3.0 * PI && a.is_finite() {
        libm::remainderf(a, TAU)
    } else {
        a
    };
    let a = if a > PI {
        a - TAU
    } else if a <= -PI {
        a + TAU
    } else {
        a
    };
    // Rounding can leave −π (or a hair past π) after the correction.
    if a <= -PI || a > PI { PI } else { a }
}

/// The point robot in the SPEC §1 arena.
#[derive(Debug, Clone)]
pub struct NavWorld {
    config: NavConfig,
    pose: Pose,
}

impl NavWorld {
    /// Short names of the observation's components, in order (the column
    /// names of transition logs and traces, and of the model file).
    pub const OBSERVATION_NAMES: [&'static str; 4] = ["d1", "th1", "d2", "th2"];

    /// A world with the given constants, the robot at the first start
    /// position (call [`World::reset`] before an episode).
    pub fn new(config: NavConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        let heading = match config.start_heading {
            StartHeading::Random => PI / 2.0,
            StartHeading::Fixed(h) => wrap_angle(h),
        };
        Ok(Self {
            config,
            pose: Pose {
                x: config.start_x_min,
                y: config.start_y,
                heading,
            },
        })
    }

    /// The constants of this world.
    pub fn config(&self) -> &NavConfig {
        &self.config
    }

    /// The robot's current pose.
    pub fn pose(&self) -> Pose {
        self.pose
    }

    /// Places the robot at an exact pose (tests, plots, replays of logs).
    pub fn set_pose(&mut self, pose: Pose) {
        self.pose = Pose {
            heading: wrap_angle(pose.heading),
            ..pose
        };
    }

    /// What the robot observes at `pose`: `(d1, θ1, d2, θ2)`.
    pub fn observe_pose(&self, pose: Pose) -> [f32; 4] {
        let (d1, t1) = polar(pose, self.config.goal);
        let (d2, t2) = polar(pose, self.config.obstacle);
        [d1, t1, d2, t2]
    }

    fn draw_start<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        let c = &self.config;
        let x = uniform_f32(rng, c.start_x_min, c.start_x_max);
        let heading = match c.start_heading {
            StartHeading::Random => wrap_angle(PI - TAU * unit_f32(rng)),
            StartHeading::Fixed(h) => wrap_angle(h),
        };
        self.pose = Pose {
            x,
            y: c.start_y,
            heading,
        };
    }

    fn inside_arena(&self, x: f32, y: f32) -> bool {
        let c = &self.config;
        x >= c.arena_min && x <= c.arena_max && y >= c.arena_min && y <= c.arena_max
    }

    /// Whether the segment from `(x0, y0)` to `(x1, y1)` meets the obstacle disk.
    fn segment_hits_obstacle(&self, x0: f32, y0: f32, x1: f32, y1: f32) -> bool {
        let [cx, cy] = self.config.obstacle;
        let r = self.config.obstacle_radius;
        let dx = x1 - x0;
        let dy = y1 - y0;
        let len2 = dx * dx + dy * dy;
        // Parameter of the point of the segment closest to the centre.
        let t = if len2 > 0.0 {
            let t = ((cx - x0) * dx + (cy - y0) * dy) / len2;
            t.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let px = x0 + t * dx - cx;
        let py = y0 + t * dy - cy;
        px * px + py * py <= r * r
    }
}

/// Distance and bearing (relative to the heading) from `pose` to `target`.
fn polar(pose: Pose, target: [f32; 2]) -> (f32, f32) {
    let dx = target[0] - pose.x;
    let dy = target[1] - pose.y;
    let d = libm::sqrtf(dx * dx + dy * dy);
    let bearing = libm::atan2f(dy, dx);
    (d, wrap_angle(bearing - pose.heading))
}

impl NavWorld {
    /// The world's name in model files.
    pub const NAME: &'static str = crate::model::NAVIGATION;
    /// Observation dimension.
    pub const OBS_DIM: usize = 4;
    /// Number of actions.
    pub const N_ACTIONS: usize = 4;
}

impl World for NavWorld {
    type Obs = [f32; 4];

    fn name(&self) -> &str {
        Self::NAME
    }

    fn obs_dim(&self) -> usize {
        Self::OBS_DIM
    }

    fn n_actions(&self) -> usize {
        Self::N_ACTIONS
    }

    fn observation_name(&self, i: usize) -> Option<&str> {
        Self::OBSERVATION_NAMES.get(i).copied()
    }

    fn action_name(&self, k: usize) -> Option<&str> {
        NavAction::from_index(k).map(NavAction::name)
    }

    /// Distances within the arena's diagonal, angles in (−π, π] (periodic).
    fn observation_bounds(&self, i: usize) -> Option<Bounds> {
        let c = &self.config;
        let side = c.arena_max - c.arena_min;
        let diag = libm::sqrtf(2.0 * side * side);
        match i {
            0 | 2 => Some(Bounds {
                low: 0.0,
                high: diag,
                periodic: false,
            }),
            1 | 3 => Some(Bounds {
                low: -PI,
                high: PI,
                periodic: true,
            }),
            _ => None,
        }
    }

    fn trial_cap(&self) -> u32 {
        self.config.trial_cap
    }

    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<[f32; 4], WorldError> {
        self.draw_start(rng);
        Ok(self.observe())
    }

    fn observe(&self) -> [f32; 4] {
        self.observe_pose(self.pose)
    }

    fn step<R: Rng + ?Sized>(
        &mut self,
        action: usize,
        rng: &mut R,
    ) -> Result<StepOutcome<[f32; 4]>, WorldError> {
        let action = NavAction::from_index(action).ok_or(WorldError::InvalidAction {
            action,
            n_actions: Self::N_ACTIONS,
        })?;
        let mut collided = false;
        let mut reset = false;
        match action {
            NavAction::Advance | NavAction::Retreat => {
                let sign = if action == NavAction::Advance {
                    1.0
                } else {
                    -1.0
                };
                let p = self.pose;
                let len = sign * self.config.step;
                let nx = p.x + len * libm::cosf(p.heading);
                let ny = p.y + len * libm::sinf(p.heading);
                if self.segment_hits_obstacle(p.x, p.y, nx, ny) {
                    collided = true;
                } else if self.inside_arena(nx, ny) {
                    self.pose.x = nx;
                    self.pose.y = ny;
                } else {
                    self.draw_start(rng);
                    reset = true;
                }
            }
            NavAction::Left => self.pose.heading = wrap_angle(self.pose.heading + self.config.turn),
            NavAction::Right => {
                self.pose.heading = wrap_angle(self.pose.heading - self.config.turn)
            }
        }
        let observation = self.observe();
        let goal = self.is_goal(&observation);
        Ok(StepOutcome {
            observation,
            reward: STEP_REWARD,
            terminated: goal,
            truncated: false,
            goal,
            collided,
            reset,
        })
    }

    fn is_goal(&self, obs: &[f32; 4]) -> bool {
        obs[0] <= self.config.goal_radius
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_start_range_inside_the_obstacle_is_rejected() {
        assert!(NavConfig::default().validate().is_ok());
        let c = NavConfig {
            start_y: -0.3,
            ..NavConfig::default()
        };
        assert_eq!(
            c.validate(),
            Err(ConfigError::Geometry {
                what: "the start range must lie outside the obstacle"
            })
        );
    }
}
