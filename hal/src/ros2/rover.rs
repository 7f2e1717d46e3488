//! [`Ros2Rover`]: the `hal` traits on ROS 2 topics, for the physical rover (or `simrover`
//! served over ROS 2). Sensor data arrive on subscriptions and are validated before they reach
//! the executive: every message taken is checked, including the frames that arrive between
//! captures (which are not used), and each malformed one is counted and logged (rate-limited,
//! see [`Tally`]). Commands are published. A watchdog thread stops the drive when commands stop
//! coming while the rover moves (the executive stopped or erred), and every lost localisation
//! and the rover's drop stop it too.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use ros2_client::{Client, Publisher, Subscription};

use crate::error::HalError;
use crate::frame::{CameraModel, Frame};
use crate::geometry::{Pose2, Stamped, Twist2};
use crate::ros_msg as types;
use crate::traits::{ArmCamera, Clock, Localization, OmniDrive, UvLamp};

use super::config::{LampInterface, PoseStamp, PoseType, Ros2Config};
use super::link::{drain, Link};
use super::msgs::{
    check_image, image_to_frame, pose_to_pose2, twist_to_msg, Bool, Image, OccupancyGrid, Odometry,
    PoseStamped, SetBoolRequest, SetBoolResponse, Time, Twist,
};
use super::tally::Tally;

/// The longest sleep of [`Clock::wait`] between two looks at the subscriptions: with the
/// default queue depth of 4, a camera at 5 Hz fills its queue in 0.8 s, and a message pushed out
/// of a full queue is lost before it can be checked.
const POLL_PERIOD: Duration = Duration::from_millis(20);

/// The age of a pose stamped `stamp` (wall-clock seconds since the UNIX epoch) at wall time
/// `now_s`: a stamp up to `tolerance_s` in the future is age zero; a zero stamp, one further in
/// the future, or a non-finite age is an error saying why the stamp is not trusted.
fn stamp_age_s(stamp: Time, now_s: f64, tolerance_s: f64) -> Result<f64, String> {
    if stamp == Time::default() {
        return Err("the pose is not stamped (header.stamp is zero)".to_string());
    }
    let age_s = now_s - stamp.seconds();
    if !age_s.is_finite() {
        return Err(format!("stamp {:.3} s cannot be compared", stamp.seconds()));
    }
    if age_s < -tolerance_s {
        return Err(format!(
            "stamp is {:.3} s in the future (more than pose_stamp_tolerance_s = {tolerance_s} s; \
             are the clocks synchronised?)",
            -age_s
        ));
    }
    Ok(age_s.max(0.0))
}

/// The host's wall clock, seconds since the UNIX epoch (ROS time).
fn wall_clock_s() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

enum PoseSub {
    Stamped(Subscription<PoseStamped>),
    Odometry(Subscription<Odometry>),
}

/// The UV lamp's switch: a topic or a service.
// One per rover, held for its lifetime: the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
enum LampSwitch {
    Topic(Publisher<Bool>),
    Service(Client<SetBoolRequest, SetBoolResponse>),
}

/// What the watchdog watches.
struct DriveState {
    last_command: Instant,
    moving: bool,
}

/// The rover over ROS 2 (see the module docs).
pub struct Ros2Rover {
    config: Ros2Config,
    link: Link,
    image: Subscription<Image>,
    pose_sub: PoseSub,
    cmd_vel: Arc<Publisher<Twist>>,
    uv: LampSwitch,
    beliefs: Vec<(String, Publisher<OccupancyGrid>)>,
    latest_pose: Option<(Pose2, Instant)>,
    lamp_switched: Option<Instant>,
    /// The lamp service has answered at least once (discovery is done).
    lamp_answered: bool,
    start: Instant,
    drive: Arc<Mutex<DriveState>>,
    stop_watchdog: Arc<AtomicBool>,
    watchdog: Option<JoinHandle<()>>,
    /// Images refused since the start (undecodable, or a header that disagrees with the data).
    refused_images: Tally,
    /// Poses refused since the start (undecodable, non-finite, in another frame).
    refused_poses: Tally,
    /// Poses refused because their `header.frame_id` was not `topics.pose_frame_id`.
    frame_mismatches: usize,
    /// Poses whose header stamp was not trusted (`pose_stamp = "header"`): aged from arrival.
    stamp_fallbacks: Tally,
}

impl Ros2Rover {
    /// Joins the domain and creates the node, its subscriptions and publishers.
    pub fn connect(config: Ros2Config) -> Result<Self, HalError> {
        let mut link = Link::open(&config, &config.node_name)?;
        let t = config.topics.clone();
        let image = link.subscription(&t.image, types::IMAGE, false)?;
        let pose_sub = match t.pose_type {
            PoseType::PoseStamped => {
                PoseSub::Stamped(link.subscription(&t.pose, types::POSE_STAMPED, false)?)
            }
            PoseType::Odometry => {
                PoseSub::Odometry(link.subscription(&t.pose, types::ODOMETRY, false)?)
            }
        };
        let cmd_vel = Arc::new(link.publisher(&t.cmd_vel, types::TWIST, true)?);
        let uv = match config.lamp {
            LampInterface::Topic => {
                LampSwitch::Topic(link.publisher(&t.uv_lamp, types::BOOL, true)?)
            }
            LampInterface::Service => LampSwitch::Service(link.client(
                &t.uv_lamp,
                types::SET_BOOL,
                config.service_mapping.into(),
            )?),
        };
        let drive = Arc::new(Mutex::new(DriveState {
            last_command: Instant::now(),
            moving: false,
        }));
        let stop_watchdog = Arc::new(AtomicBool::new(false));
        let watchdog = {
            let (drive, stop, cmd) = (drive.clone(), stop_watchdog.clone(), cmd_vel.clone());
            let period = Duration::from_secs_f64(config.watchdog_s);
            std::thread::Builder::new()
                .name("continuum-drive-watchdog".into())
                .spawn(move || {
                    while !stop.load(Ordering::Relaxed) {
                        std::thread::sleep(period / 4);
                        let Ok(mut d) = drive.lock() else { return };
                        if d.moving && d.last_command.elapsed() > period {
                            tracing::warn!(
                                "watchdog: no drive command for {:.2} s; stopping the drive",
                                d.last_command.elapsed().as_secs_f64()
                            );
                            let _ = cmd.publish(Twist::default());
                            d.moving = false;
                        }
                    }
                })
                .map_err(|e| HalError::Fault {
                    what: "drive watchdog".into(),
                    detail: e.to_string(),
                })?
        };
        Ok(Self {
            config,
            link,
            image,
            pose_sub,
            cmd_vel,
            uv,
            beliefs: Vec::new(),
            latest_pose: None,
            lamp_switched: None,
            lamp_answered: false,
            start: Instant::now(),
            drive,
            stop_watchdog,
            watchdog: Some(watchdog),
            refused_images: Tally::new(&t.image, "refused"),
            refused_poses: Tally::new(&t.pose, "refused"),
            frame_mismatches: 0,
            stamp_fallbacks: Tally::new(&t.pose, "aged from its arrival"),
        })
    }

    /// Waits until a valid pose and a valid frame have arrived (discovery over DDS takes a few
    /// seconds), up to `timeout_s` (a finite number of seconds; anything else waits not at
    /// all). When only malformed frames came, the error says so, with the latest reason.
    pub fn wait_until_ready(&mut self, timeout_s: f64) -> Result<(), HalError> {
        let wait = Duration::try_from_secs_f64(timeout_s).unwrap_or(Duration::ZERO);
        let start = Instant::now();
        let deadline = start.checked_add(wait).unwrap_or(start);
        let mut seen_image = false;
        loop {
            self.refresh_pose();
            seen_image |= !self.take_images().is_empty();
            if seen_image && self.latest_pose.is_some() {
                return Ok(());
            }
            if Instant::now() >= deadline {
                let (what, refused) = if self.latest_pose.is_none() {
                    (self.config.topics.pose.clone(), &self.refused_poses)
                } else {
                    (self.config.topics.image.clone(), &self.refused_images)
                };
                return Err(match refused.last_reason() {
                    Some(why) => HalError::InvalidData {
                        what,
                        detail: format!(
                            "no valid message within {timeout_s} s; {} refused, the latest: {why}",
                            refused.count()
                        ),
                    },
                    None => HalError::Timeout {
                        what,
                        after_s: timeout_s,
                    },
                });
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Messages refused so far (malformed images, malformed poses, poses in another frame).
    pub fn rejected(&self) -> usize {
        self.refused_images.count() + self.refused_poses.count()
    }

    /// Images refused so far: undecodable, or whose header disagrees with their data.
    pub fn rejected_images(&self) -> usize {
        self.refused_images.count()
    }

    /// Poses refused so far: undecodable, non-finite, degenerate or in another frame.
    pub fn rejected_poses(&self) -> usize {
        self.refused_poses.count()
    }

    /// Poses refused so far because their frame was not `topics.pose_frame_id`.
    pub fn frame_mismatches(&self) -> usize {
        self.frame_mismatches
    }

    /// Poses so far whose header stamp was not trusted and were aged from their arrival
    /// instead (`pose_stamp = "header"`).
    pub fn stamp_fallbacks(&self) -> usize {
        self.stamp_fallbacks.count()
    }

    /// Publishes one belief map (`nav_msgs/msg/OccupancyGrid`) on `<belief_prefix><name>`.
    pub fn publish_belief(&mut self, name: &str, grid: OccupancyGrid) -> Result<(), HalError> {
        let index = match self.beliefs.iter().position(|(n, _)| n == name) {
            Some(i) => i,
            None => {
                let topic = format!("{}{name}", self.config.topics.belief_prefix);
                let p = self.link.publisher(&topic, types::OCCUPANCY_GRID, false)?;
                self.beliefs.push((name.to_string(), p));
                self.beliefs.len() - 1
            }
        };
        self.beliefs[index]
            .1
            .publish(grid)
            .map_err(|e| HalError::Disconnected {
                what: format!("belief map {name}"),
                detail: e.to_string(),
            })
    }

    fn publish_twist(&mut self, twist: Twist2) -> Result<(), HalError> {
        let moving = twist.vx_mps != 0.0 || twist.vy_mps != 0.0 || twist.wz_radps != 0.0;
        if let Ok(mut d) = self.drive.lock() {
            d.last_command = Instant::now();
            d.moving = moving;
        }
        self.cmd_vel
            .publish(twist_to_msg(twist))
            .map_err(|e| HalError::Disconnected {
                what: self.config.topics.cmd_vel.clone(),
                detail: e.to_string(),
            })
    }

    /// Takes the queued frames and checks each one's header against its data (no decoding);
    /// malformed ones are refused. The well-formed ones, oldest first.
    fn take_images(&mut self) -> Vec<Image> {
        let mut valid = Vec::new();
        for img in drain(&self.image, &mut self.refused_images) {
            match check_image(&img, self.config.max_image_bytes) {
                Ok(_) => valid.push(img),
                Err(e) => self.refused_images.record(e),
            }
        }
        valid
    }

    /// Takes every queued message: the poses (the latest valid one is kept) and the frames
    /// between captures (checked, counted when malformed, and dropped).
    fn poll(&mut self) {
        self.refresh_pose();
        let _between_captures = self.take_images();
    }

    /// Takes the queued poses: valid ones update the latest pose, the others are refused.
    fn refresh_pose(&mut self) {
        let poses: Vec<_> = match &self.pose_sub {
            PoseSub::Stamped(s) => drain(s, &mut self.refused_poses)
                .into_iter()
                .map(|m| (m.header, m.pose))
                .collect(),
            PoseSub::Odometry(s) => drain(s, &mut self.refused_poses)
                .into_iter()
                .map(|m| (m.header, m.pose.pose))
                .collect(),
        };
        let frame = &self.config.topics.pose_frame_id;
        for (header, p) in poses {
            if !frame.is_empty() && header.frame_id != *frame {
                self.frame_mismatches += 1;
                self.refused_poses.record(format!(
                    "a pose in frame `{}`, not `{frame}`",
                    header.frame_id
                ));
                continue;
            }
            let pose = match pose_to_pose2(&p) {
                Ok(pose) => pose,
                Err(e) => {
                    self.refused_poses.record(e);
                    continue;
                }
            };
            let arrived = Instant::now();
            let at = match self.config.pose_stamp {
                PoseStamp::Arrival => arrived,
                PoseStamp::Header => {
                    let aged = stamp_age_s(
                        header.stamp,
                        wall_clock_s(),
                        self.config.pose_stamp_tolerance_s,
                    )
                    .and_then(|age_s| {
                        arrived
                            .checked_sub(Duration::from_secs_f64(age_s))
                            .ok_or_else(|| format!("stamp {age_s:.3} s old is out of range"))
                    });
                    match aged {
                        Ok(at) => at,
                        Err(why) => {
                            self.stamp_fallbacks.record(why);
                            arrived
                        }
                    }
                }
            };
            self.latest_pose = Some((pose, at));
        }
    }
}

impl ArmCamera for Ros2Rover {
    fn capture(&mut self) -> Result<Frame, HalError> {
        // Frames already queued were taken before this request (before the lamp switched or the
        // rover stopped): the capture is the first frame that arrives after it. The stale ones
        // are still checked, so that a malformed one is counted.
        let _stale = self.take_images();
        let deadline = Instant::now() + Duration::from_secs_f64(self.config.image_timeout_s);
        let settle = Duration::from_secs_f64(self.config.lamp_settle_s);
        while Instant::now() < deadline {
            let settled = self.lamp_switched.is_none_or(|t| t.elapsed() >= settle);
            for img in self.take_images() {
                if !settled {
                    continue;
                }
                match image_to_frame(&img, self.now_s(), self.config.max_image_bytes) {
                    Ok(frame) => return Ok(frame),
                    Err(e) => self.refused_images.record(e),
                }
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        Err(HalError::Timeout {
            what: self.config.topics.image.clone(),
            after_s: self.config.image_timeout_s,
        })
    }

    fn model(&self) -> CameraModel {
        self.config.camera
    }
}

impl UvLamp for Ros2Rover {
    /// With `lamp = "service"`, returns once the lamp's server answered: `HalError::Fault` when
    /// it refused, `HalError::Timeout` when it did not answer within `lamp_timeout_s`.
    fn set_uv(&mut self, on: bool) -> Result<(), HalError> {
        self.lamp_switched = Some(Instant::now());
        let name = &self.config.topics.uv_lamp;
        let lost = |e: &dyn std::fmt::Display| HalError::Disconnected {
            what: name.clone(),
            detail: e.to_string(),
        };
        let client = match &self.uv {
            LampSwitch::Topic(publisher) => {
                return publisher.publish(Bool { data: on }).map_err(|e| lost(&e));
            }
            LampSwitch::Service(client) => client,
        };
        // A request sent before discovery matched the server is lost, so until the server has
        // answered once, the request is repeated until an answer to any copy comes; after that
        // the topics are matched and reliable, and one request per switch is sent.
        let timeout = Duration::from_secs_f64(self.config.lamp_timeout_s);
        let resend = (timeout / 8).max(Duration::from_millis(50));
        let repeat = !self.lamp_answered;
        let started = Instant::now();
        let mut sent = Vec::new();
        let mut last_sent: Option<Instant> = None;
        let answer = loop {
            if started.elapsed() >= timeout {
                break None;
            }
            if last_sent.is_none() || (repeat && last_sent.is_some_and(|t| t.elapsed() >= resend)) {
                sent.push(
                    client
                        .send_request(SetBoolRequest { data: on })
                        .map_err(|e| lost(&e))?,
                );
                last_sent = Some(Instant::now());
            }
            let mut reply = None;
            loop {
                match client.receive_response() {
                    Ok(Some((id, r))) if sent.contains(&id) => {
                        reply = Some(r);
                        break;
                    }
                    // Another client's answer, or one to a request of an earlier switch.
                    Ok(Some(_)) => {}
                    Ok(None) => break,
                    Err(e) => {
                        tracing::error!("{name}: an answer that does not deserialise: {e}");
                        break;
                    }
                }
            }
            if reply.is_some() {
                break reply;
            }
            std::thread::sleep(Duration::from_millis(2));
        };
        let Some(reply) = answer else {
            return Err(HalError::Timeout {
                what: format!("{name} (std_srvs/srv/SetBool)"),
                after_s: self.config.lamp_timeout_s,
            });
        };
        self.lamp_answered = true;
        // The lamp switched (or not) when the server answered: the settling starts now.
        self.lamp_switched = Some(Instant::now());
        if reply.success {
            Ok(())
        } else {
            Err(HalError::Fault {
                what: format!("uv lamp ({})", self.config.topics.uv_lamp),
                detail: format!(
                    "switching {} was refused: {}",
                    if on { "on" } else { "off" },
                    reply.message
                ),
            })
        }
    }
}

impl OmniDrive for Ros2Rover {
    fn command(&mut self, twist: Twist2) -> Result<(), HalError> {
        if ![twist.vx_mps, twist.vy_mps, twist.wz_radps]
            .iter()
            .all(|v| v.is_finite())
        {
            let _ = self.publish_twist(Twist2::default());
            return Err(HalError::InvalidCommand {
                what: "drive".into(),
                detail: format!(
                    "a twist that is not finite: vx {} m/s, vy {} m/s, wz {} rad/s",
                    twist.vx_mps, twist.vy_mps, twist.wz_radps
                ),
            });
        }
        self.publish_twist(twist)
    }

    fn stop(&mut self) -> Result<(), HalError> {
        self.publish_twist(Twist2::default())
    }
}

impl Localization for Ros2Rover {
    fn pose(&mut self) -> Result<Stamped<Pose2>, HalError> {
        self.poll();
        let deadline = Instant::now() + Duration::from_secs_f64(self.config.pose_timeout_s);
        loop {
            if let Some((pose, at)) = self.latest_pose {
                if at.elapsed().as_secs_f64() <= self.config.pose_timeout_s {
                    let stamp = self.now_s() - at.elapsed().as_secs_f64();
                    return Ok(Stamped::new(pose, stamp));
                }
            }
            if Instant::now() >= deadline {
                // Lost localisation: the drive must not go on blind.
                let _ = self.publish_twist(Twist2::default());
                return Err(HalError::Timeout {
                    what: self.config.topics.pose.clone(),
                    after_s: self.config.pose_timeout_s,
                });
            }
            std::thread::sleep(Duration::from_millis(2));
            self.poll();
        }
    }
}

impl Clock for Ros2Rover {
    fn now_s(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    /// Sleeps `dt_s`, looking at the subscriptions every `POLL_PERIOD` (20 ms) meanwhile, so
    /// that no message is pushed out of a full queue unchecked.
    fn wait(&mut self, dt_s: f64) -> Result<(), HalError> {
        let Some(total) = (dt_s >= 0.0)
            .then(|| Duration::try_from_secs_f64(dt_s).ok())
            .flatten()
        else {
            return Err(HalError::InvalidCommand {
                what: "clock".into(),
                detail: format!("cannot wait {dt_s} s"),
            });
        };
        let now = Instant::now();
        let Some(until) = now.checked_add(total) else {
            return Err(HalError::InvalidCommand {
                what: "clock".into(),
                detail: format!("cannot wait {dt_s} s"),
            });
        };
        loop {
            self.poll();
            let left = until.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Ok(());
            }
            std::thread::sleep(left.min(POLL_PERIOD));
        }
    }
}

impl Drop for Ros2Rover {
    fn drop(&mut self) {
        let _ = self.cmd_vel.publish(Twist::default());
        self.stop_watchdog.store(true, Ordering::Relaxed);
        if let Some(w) = self.watchdog.take() {
            let _ = w.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_stamps_age_on_the_wall_clock_within_the_future_tolerance() {
        let stamp = Time::from_seconds(1000.25);
        let age = stamp_age_s(stamp, 1000.5, 0.5).unwrap_or(f64::NAN);
        assert!((age - 0.25).abs() < 1e-6, "{age}");
        // Slightly in the future (clock offset within the tolerance): age zero.
        assert_eq!(stamp_age_s(stamp, 1000.0, 0.5), Ok(0.0));
        // Further in the future, or unstamped: not trusted.
        let err = stamp_age_s(stamp, 999.0, 0.5).unwrap_err();
        assert!(err.contains("pose_stamp_tolerance_s"), "{err}");
        let err = stamp_age_s(Time::default(), 1000.0, 0.5).unwrap_err();
        assert!(err.contains("not stamped"), "{err}");
    }
}
