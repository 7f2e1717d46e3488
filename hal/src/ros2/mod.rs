//! The ROS 2 backend (feature `ros2`), on `ros2-client` (pure Rust over RustDDS, no ROS
//! installation needed). [`Ros2Rover`] implements the `hal` traits for the physical rover:
//!
//! | device | topic (default) | type | direction |
//! |---|---|---|---|
//! | arm camera | `/arm_camera/image_raw` | `sensor_msgs/msg/Image` (`rgb8`, `bgr8`, `mono8`) | in |
//! | localisation | `/localization/pose` | `geometry_msgs/msg/PoseStamped` or `nav_msgs/msg/Odometry` | in |
//! | drive | `/cmd_vel` | `geometry_msgs/msg/Twist`, body frame (REP-103) | out |
//! | UV lamp | `/uv_lamp` | `std_msgs/msg/Bool`, or the service `std_srvs/srv/SetBool` | out |
//! | belief maps | `/belief/<name>` | `nav_msgs/msg/OccupancyGrid` | out |
//!
//! [`Ros2Device`] is the other side of the same interface, to serve a simulated rover. Topic
//! names, QoS, the domain id and timeouts are [`Ros2Config`]. Images whose data are not
//! `step x height` bytes, with an unknown encoding or over the size limit, and non-finite poses
//! or commands are refused with a logged error and never reach the caller.

mod config;
mod device;
mod link;
pub mod msgs;
mod rover;
mod tally;

pub use config::{
    LampInterface, PoseStamp, PoseType, Ros2Config, Ros2Topics, ServiceMapping, MAX_HISTORY_DEPTH,
    MAX_WAIT_S,
};
pub use device::{DeviceCommands, Ros2Device};
pub use rover::Ros2Rover;
