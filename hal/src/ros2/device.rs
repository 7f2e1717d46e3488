//! [`Ros2Device`]: the rover's side of the interface, for serving a rover (the simulated one)
//! over ROS 2: it takes drive commands and lamp switches and publishes frames and poses on the
//! same topics and types [`super::Ros2Rover`] uses.

use ros2_client::{Publisher, Server, Subscription};

use crate::error::HalError;
use crate::frame::Frame;
use crate::geometry::{Pose2, Twist2};
use crate::ros_msg as types;

use super::config::{LampInterface, PoseType, Ros2Config};
use super::link::{drain, Link};
use super::msgs::{
    frame_to_image, msg_to_twist, pose2_to_pose, Bool, Header, Image, Odometry, PoseStamped,
    PoseWithCovariance, SetBoolRequest, SetBoolResponse, Time, Twist,
};
use super::tally::Tally;

enum PosePub {
    Stamped(Publisher<PoseStamped>),
    Odometry(Publisher<Odometry>),
}

/// The lamp's side of the switch: a topic or a service.
// One per rover, held for its lifetime: the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
enum LampInput {
    Topic(Subscription<Bool>),
    Service(Server<SetBoolRequest, SetBoolResponse>),
}

/// Commands received since the last poll.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DeviceCommands {
    /// The latest valid drive command, if any arrived.
    pub twist: Option<Twist2>,
    /// The lamp state last switched to, if a lamp command arrived (already applied through
    /// [`Ros2Device::poll_with`]'s switch; over a service, only switches that succeeded).
    pub uv_on: Option<bool>,
    /// Commands refused (undecodable or non-finite twists, undecodable lamp switches).
    pub rejected: usize,
}

/// The device side of the ROS 2 interface (see the module docs).
pub struct Ros2Device {
    config: Ros2Config,
    _link: Link,
    cmd_vel: Subscription<Twist>,
    uv: LampInput,
    image: Publisher<Image>,
    pose: PosePub,
    refused_twists: Tally,
    refused_lamp: Tally,
}

fn lost(what: &str, e: impl std::fmt::Display) -> HalError {
    HalError::Disconnected {
        what: what.to_string(),
        detail: e.to_string(),
    }
}

impl Ros2Device {
    /// Joins the domain as `node_name` and creates the topics.
    pub fn serve(config: Ros2Config, node_name: &str) -> Result<Self, HalError> {
        let mut link = Link::open(&config, node_name)?;
        let t = config.topics.clone();
        let cmd_vel = link.subscription(&t.cmd_vel, types::TWIST, true)?;
        let uv = match config.lamp {
            LampInterface::Topic => {
                LampInput::Topic(link.subscription(&t.uv_lamp, types::BOOL, true)?)
            }
            LampInterface::Service => LampInput::Service(link.server(
                &t.uv_lamp,
                types::SET_BOOL,
                config.service_mapping.into(),
            )?),
        };
        let image = link.publisher(&t.image, types::IMAGE, false)?;
        let pose = match t.pose_type {
            PoseType::PoseStamped => {
                PosePub::Stamped(link.publisher(&t.pose, types::POSE_STAMPED, false)?)
            }
            PoseType::Odometry => {
                PosePub::Odometry(link.publisher(&t.pose, types::ODOMETRY, false)?)
            }
        };
        Ok(Self {
            refused_twists: Tally::new(&t.cmd_vel, "refused"),
            refused_lamp: Tally::new(&t.uv_lamp, "refused"),
            config,
            _link: link,
            cmd_vel,
            uv,
            image,
            pose,
        })
    }

    /// Takes the commands that arrived since the last call; lamp switches are accepted as they
    /// come (see [`Ros2Device::poll_with`]).
    pub fn poll(&mut self) -> DeviceCommands {
        self.poll_with(|_| Ok(()))
    }

    /// Takes the commands that arrived since the last call, switching the lamp through
    /// `switch_lamp` for each lamp command in order: over a service, its outcome is the answer
    /// (`Err(why)` answers `success: false` with `why`); over a topic, an error is logged.
    pub fn poll_with(
        &mut self,
        mut switch_lamp: impl FnMut(bool) -> Result<(), String>,
    ) -> DeviceCommands {
        let mut out = DeviceCommands::default();
        let refused_before = self.refused_twists.count() + self.refused_lamp.count();
        let topics = &self.config.topics;
        for m in drain(&self.cmd_vel, &mut self.refused_twists) {
            match msg_to_twist(&m) {
                Ok(t) => out.twist = Some(t),
                Err(e) => self.refused_twists.record(e),
            }
        }
        match &self.uv {
            LampInput::Topic(sub) => {
                for m in drain(sub, &mut self.refused_lamp) {
                    if let Err(why) = switch_lamp(m.data) {
                        tracing::warn!("{}: the lamp did not switch: {why}", topics.uv_lamp);
                    }
                    out.uv_on = Some(m.data);
                }
            }
            LampInput::Service(server) => loop {
                match server.receive_request() {
                    Ok(Some((id, request))) => {
                        let outcome = switch_lamp(request.data);
                        let state = if request.data { "on" } else { "off" };
                        let reply = match &outcome {
                            Ok(()) => SetBoolResponse {
                                success: true,
                                message: format!("UV lamp {state}"),
                            },
                            Err(why) => SetBoolResponse {
                                success: false,
                                message: why.clone(),
                            },
                        };
                        if outcome.is_ok() {
                            out.uv_on = Some(request.data);
                        }
                        if let Err(e) = server.send_response(id, reply) {
                            tracing::error!("{}: the answer was not sent: {e}", topics.uv_lamp);
                        }
                    }
                    Ok(None) => break,
                    Err(e) => {
                        self.refused_lamp
                            .record(format!("a request that does not deserialise ({e})"));
                        break;
                    }
                }
            },
        }
        out.rejected = self.refused_twists.count() + self.refused_lamp.count() - refused_before;
        out
    }

    /// Publishes the rover's pose in the `map` frame.
    pub fn publish_pose(&mut self, pose: Pose2, stamp_s: f64) -> Result<(), HalError> {
        let header = Header {
            stamp: Time::from_seconds(stamp_s),
            frame_id: "map".into(),
        };
        let p = pose2_to_pose(pose);
        let what = &self.config.topics.pose;
        match &self.pose {
            PosePub::Stamped(publisher) => publisher
                .publish(PoseStamped { header, pose: p })
                .map_err(|e| lost(what, e)),
            PosePub::Odometry(publisher) => publisher
                .publish(Odometry {
                    header,
                    child_frame_id: "base_link".into(),
                    pose: PoseWithCovariance {
                        pose: p,
                        ..PoseWithCovariance::default()
                    },
                    ..Odometry::default()
                })
                .map_err(|e| lost(what, e)),
        }
    }

    /// Publishes one camera frame.
    pub fn publish_image(&mut self, frame: &Frame, stamp_s: f64) -> Result<(), HalError> {
        self.image
            .publish(frame_to_image(
                frame,
                Time::from_seconds(stamp_s),
                "arm_camera",
            ))
            .map_err(|e| lost(&self.config.topics.image, e))
    }

    /// Publishes a raw image message as it is (for tests of the receiving side's checks).
    pub fn publish_raw_image(&mut self, image: Image) -> Result<(), HalError> {
        self.image
            .publish(image)
            .map_err(|e| lost(&self.config.topics.image, e))
    }
}
