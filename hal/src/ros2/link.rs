//! The DDS participant and node both sides of the interface share, and typed topics on it.

use ros2_client::names::NameError;
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{
    Client, Context, ContextOptions, Message, MessageTypeName, Name, Node, NodeName, NodeOptions,
    Publisher, QosProfile, ReadError, Server, ServiceTypeName, Subscription,
};
use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::error::HalError;
use crate::ros_msg::RosType;

use super::config::Ros2Config;
use super::tally::Tally;

fn disconnected(what: &str, detail: impl std::fmt::Display) -> HalError {
    HalError::Disconnected {
        what: what.to_string(),
        detail: detail.to_string(),
    }
}

/// A name refused by ros2-client, in a sentence (its own text is debug-like).
fn name_refused(namespace: &str, base: &str, e: &NameError) -> String {
    let why = match e {
        NameError::Empty => "the name is empty".to_string(),
        NameError::BadChar(c) => format!("character '{}' is not allowed", c.escape_debug()),
        NameError::BadSlash(..) => {
            "a slash is misplaced (two in a row, or one at the end)".to_string()
        }
    };
    format!("`{namespace}` + `{base}` is not a ROS 2 name: {why}")
}

/// One ROS 2 node on one domain.
pub(crate) struct Link {
    // Kept so that the participant lives as long as the node.
    _context: Context,
    node: Node,
    depth: usize,
    reliable: bool,
}

/// `"/a/b"` as (namespace, base name) for `Name::new`.
fn split(topic: &str) -> (String, String) {
    let t = topic.trim_end_matches('/');
    match t.rfind('/') {
        Some(0) | None => ("/".to_string(), t.trim_start_matches('/').to_string()),
        Some(i) => (t[..i].to_string(), t[i + 1..].to_string()),
    }
}

impl Link {
    /// Joins the configured domain as the named node.
    pub(crate) fn open(config: &Ros2Config, node_name: &str) -> Result<Self, HalError> {
        config
            .validate()
            .map_err(|e| disconnected("ros2 configuration", e))?;
        let context = Context::with_options(ContextOptions::new().domain_id(config.domain_id))
            .map_err(|e| disconnected("ros2 context", e))?;
        let name = NodeName::new(&config.namespace, node_name).map_err(|e| {
            disconnected(
                "ros2 node name",
                name_refused(&config.namespace, node_name, &e),
            )
        })?;
        let node = context
            .new_node(name, NodeOptions::new().enable_rosout(false))
            .map_err(|e| disconnected("ros2 node", e))?;
        Ok(Self {
            _context: context,
            node,
            depth: config.history_depth,
            reliable: config.reliable_commands,
        })
    }

    fn qos(&self, reliable: bool) -> QosProfile {
        let q = QosProfile::publisher_default()
            .durability(Durability::Volatile)
            .history(History::KeepLast { depth: self.depth });
        if reliable {
            q.reliability_reliable(WhenFull::DEFAULT)
        } else {
            q.reliability_best_effort()
        }
    }

    fn topic(
        &self,
        topic: &str,
        RosType {
            package,
            name: type_name,
            ..
        }: RosType,
        reliable: bool,
    ) -> Result<ros2_client::dds::rustdds::Topic, HalError> {
        let (ns, base) = split(topic);
        let name =
            Name::new(&ns, &base).map_err(|e| disconnected(topic, name_refused(&ns, &base, &e)))?;
        self.node
            .create_topic(
                &name,
                MessageTypeName::new(package, type_name),
                &self.qos(reliable),
            )
            .map_err(|e| disconnected(topic, e))
    }

    /// A publisher; `command` topics use the configured reliability, sensor streams best effort.
    pub(crate) fn publisher<M: Serialize>(
        &mut self,
        topic: &str,
        ty: RosType,
        command: bool,
    ) -> Result<Publisher<M>, HalError> {
        let reliable = command && self.reliable;
        let t = self.topic(topic, ty, reliable)?;
        let qos = self.qos(reliable);
        self.node
            .create_publisher(&t, Some(qos))
            .map_err(|e| disconnected(topic, e))
    }

    /// A subscription (see [`Link::publisher`] for the reliability).
    pub(crate) fn subscription<M: DeserializeOwned + 'static>(
        &mut self,
        topic: &str,
        ty: RosType,
        command: bool,
    ) -> Result<Subscription<M>, HalError> {
        let reliable = command && self.reliable;
        let t = self.topic(topic, ty, reliable)?;
        let qos = self.qos(reliable);
        self.node
            .create_subscription(&t, Some(qos))
            .map_err(|e| disconnected(topic, e))
    }
}

impl Link {
    /// A service endpoint (a client or a server, by `create`) with reliable requests and
    /// replies, as ROS 2's service defaults.
    fn service<T>(
        &mut self,
        name: &str,
        RosType {
            package,
            name: type_name,
            ..
        }: RosType,
        create: impl FnOnce(
            &mut Node,
            &Name,
            &ServiceTypeName,
            QosProfile,
        ) -> Result<T, ros2_client::CreateError>,
    ) -> Result<T, HalError> {
        let (ns, base) = split(name);
        let service =
            Name::new(&ns, &base).map_err(|e| disconnected(name, name_refused(&ns, &base, &e)))?;
        let qos = self.qos(true);
        create(
            &mut self.node,
            &service,
            &ServiceTypeName::new(package, type_name),
            qos,
        )
        .map_err(|e| disconnected(name, e))
    }

    /// A service client.
    pub(crate) fn client<Req: Message + Clone + 'static, Resp: Message + 'static>(
        &mut self,
        name: &str,
        ty: RosType,
        mapping: ros2_client::ServiceMapping,
    ) -> Result<Client<Req, Resp>, HalError> {
        self.service(name, ty, |node, service, ty, qos| {
            node.create_client(mapping, service, ty, qos.clone(), qos)
        })
    }

    /// A service server.
    pub(crate) fn server<Req: Message + Clone + 'static, Resp: Message + 'static>(
        &mut self,
        name: &str,
        ty: RosType,
        mapping: ros2_client::ServiceMapping,
    ) -> Result<Server<Req, Resp>, HalError> {
        self.service(name, ty, |node, service, ty, qos| {
            node.create_server(mapping, service, ty, qos.clone(), qos)
        })
    }
}

/// Takes every queued message; those that do not deserialise (malformed on the wire) are
/// refused: counted and logged in `refused`. The reader moves past a sample that fails to
/// deserialise, so the messages after it are still taken.
pub(crate) fn drain<M: DeserializeOwned + 'static>(
    sub: &Subscription<M>,
    refused: &mut Tally,
) -> Vec<M> {
    let mut out = Vec::new();
    loop {
        match sub.take() {
            Ok(Some((m, _))) => out.push(m),
            Ok(None) => break,
            Err(ReadError::Deserialization { reason }) => {
                refused.record(format!("a message that does not deserialise ({reason})"));
            }
            Err(e) => {
                tracing::error!("{}: reading failed: {e}", refused.topic());
                break;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::split;

    #[test]
    fn topic_names_split_into_namespace_and_base() {
        assert_eq!(split("/cmd_vel"), ("/".into(), "cmd_vel".into()));
        assert_eq!(
            split("/arm_camera/image_raw"),
            ("/arm_camera".into(), "image_raw".into())
        );
        assert_eq!(
            split("/belief/location_type_0"),
            ("/belief".into(), "location_type_0".into())
        );
        assert_eq!(split("uv_lamp"), ("/".into(), "uv_lamp".into()));
    }
}
