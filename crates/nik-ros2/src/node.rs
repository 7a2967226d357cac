//! DDS plumbing shared by the commands: the domain participant (domain
//! id from `ROS_DOMAIN_ID`, optional loopback-only networking), the ROS 2
//! node with its spinner, names, and the QoS profiles ROS 2 tools and
//! ros2_control use.

use std::net::{IpAddr, Ipv4Addr};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use ros2_client::dds::rustdds::{DomainParticipantBuilder, Topic};
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{
    Context, Name, Node, NodeName, NodeOptions, Publisher, QosProfile, Subscription,
};

use crate::error::Ros2Error;
use crate::msg::RosType;

/// How the node joins the DDS network.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NetworkOptions {
    /// DDS domain; `None` reads `ROS_DOMAIN_ID` (unset or empty: 0).
    pub domain_id: Option<u16>,
    /// Only 127.0.0.1: discovery and data stay on this machine. The
    /// default (false) is standard DDS discovery on every interface, as
    /// a robot network needs.
    pub loopback_only: bool,
}

/// The domain id `ROS_DOMAIN_ID` asks for (ros2-client does not read it).
pub fn domain_id_from_env() -> Result<u16, Ros2Error> {
    match std::env::var("ROS_DOMAIN_ID") {
        Ok(v) if v.trim().is_empty() => Ok(0),
        Ok(v) => parse_domain_id(&v),
        Err(std::env::VarError::NotPresent) => Ok(0),
        Err(std::env::VarError::NotUnicode(v)) => {
            Err(Ros2Error::BadDomainId(v.to_string_lossy().into_owned()))
        }
    }
}

/// A domain id: an integer 0–232 (the largest for which the DDS port
/// formula stays inside the UDP port range).
pub fn parse_domain_id(text: &str) -> Result<u16, Ros2Error> {
    match text.trim().parse::<u16>() {
        Ok(d) if d <= 232 => Ok(d),
        _ => Err(Ros2Error::BadDomainId(text.to_string())),
    }
}

/// `seconds` as a wait: finite, > 0 and at most a day (a Duration of a
/// negative or huge number would panic).
pub fn wait_duration(what: &str, seconds: f64) -> Result<Duration, Ros2Error> {
    if !(seconds.is_finite() && seconds > 0.0 && seconds <= 86_400.0) {
        return Err(Ros2Error::Path(format!(
            "{what} must be a positive number of seconds (at most 86400), got {seconds}"
        )));
    }
    Ok(Duration::from_secs_f64(seconds))
}

/// A ROS name as the user writes it (`/joint_states`, `~/target`,
/// `arm/joint_states`) resolved for a node named `node` in the root
/// namespace: `~/x` is `/node/x`, relative names are under `/`.
pub fn resolve_name(name: &str, node: &str) -> Result<Name, Ros2Error> {
    let full = if let Some(rest) = name.strip_prefix("~/") {
        format!("/{node}/{rest}")
    } else if name.starts_with('/') {
        name.to_string()
    } else {
        format!("/{name}")
    };
    Name::parse(&full).map_err(|e| Ros2Error::BadName {
        name: name.to_string(),
        reason: format!("{e:?}"),
    })
}

/// A running node: its context, the node, and the spinner thread that
/// serves ROS 2's background traffic (graph discovery, parameters).
pub struct RosNode {
    pub node: Node,
    _context: Context,
    domain_id: u16,
    name: String,
}

impl RosNode {
    /// Joins the DDS domain and creates node `name` in the root namespace.
    pub fn open(name: &str, network: &NetworkOptions) -> Result<RosNode, Ros2Error> {
        let domain_id = match network.domain_id {
            Some(d) => d,
            None => domain_id_from_env()?,
        };
        let mut builder = DomainParticipantBuilder::new(domain_id);
        if network.loopback_only {
            builder = builder.with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)]);
        }
        let participant = builder
            .build()
            .map_err(|e| Ros2Error::Dds(format!("cannot join DDS domain {domain_id}: {e:?}")))?;
        let context = Context::from_domain_participant(participant)
            .map_err(|e| Ros2Error::Dds(format!("{e:?}")))?;
        let node_name = NodeName::new("/", name).map_err(|e| Ros2Error::BadName {
            name: name.to_string(),
            reason: format!("{e:?}"),
        })?;
        let mut node = context
            .new_node(node_name, NodeOptions::new().enable_rosout(true))
            .map_err(|e| Ros2Error::Dds(format!("cannot create node `{name}`: {e:?}")))?;
        let spinner = node
            .spinner()
            .map_err(|e| Ros2Error::Dds(format!("cannot start the spinner: {e:?}")))?;
        std::thread::Builder::new()
            .name("ros2-spinner".into())
            .spawn(move || {
                if let Err(e) = futures::executor::block_on(spinner.spin()) {
                    tracing::warn!("ROS 2 spinner stopped: {e:?}");
                }
            })
            .map_err(|e| Ros2Error::Dds(format!("cannot start the spinner thread: {e}")))?;
        Ok(RosNode {
            node,
            _context: context,
            domain_id,
            name: name.to_string(),
        })
    }

    pub fn domain_id(&self) -> u16 {
        self.domain_id
    }

    /// The DDS participant the node runs on.
    pub fn participant(&self) -> ros2_client::dds::rustdds::DomainParticipant {
        self._context.domain_participant()
    }

    /// `topic` (as the user wrote it, resolved for this node) with the
    /// DDS type name of `T`.
    fn topic<T: RosType>(&self, topic: &str, qos: &QosProfile) -> Result<(Topic, Name), Ros2Error> {
        let name = resolve_name(topic, &self.name)?;
        let t = self
            .node
            .create_topic(&name, T::type_name(), qos)
            .map_err(|e| Ros2Error::Dds(format!("topic {topic}: {e:?}")))?;
        Ok((t, name))
    }

    /// A subscription to `topic` with `qos`.
    pub fn subscribe<T: RosType + 'static>(
        &mut self,
        topic: &str,
        qos: QosProfile,
    ) -> Result<(Subscription<T>, Name), Ros2Error> {
        let (t, name) = self.topic::<T>(topic, &qos)?;
        let sub = self
            .node
            .create_subscription::<T>(&t, Some(qos))
            .map_err(|e| Ros2Error::Dds(format!("subscribing to {topic}: {e:?}")))?;
        Ok((sub, name))
    }

    /// A publisher on `topic` with `qos`.
    pub fn advertise<T: RosType>(
        &mut self,
        topic: &str,
        qos: QosProfile,
    ) -> Result<(Publisher<T>, Name), Ros2Error> {
        let (t, name) = self.topic::<T>(topic, &qos)?;
        let publisher = self
            .node
            .create_publisher::<T>(&t, Some(qos))
            .map_err(|e| Ros2Error::Dds(format!("publishing on {topic}: {e:?}")))?;
        Ok((publisher, name))
    }
}

/// Reliable, volatile, keep last 10: ROS 2's default ("system default")
/// for publishers and subscriptions, what a joint_trajectory_controller
/// subscribes with. A best-effort writer would never match it.
pub fn reliable() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Wait(Duration::from_millis(20)))
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// Best effort, volatile, keep last 10: a reader with it matches both
/// reliable and best-effort writers (joint states come either way).
pub fn best_effort() -> QosProfile {
    QosProfile::subscription_default()
        .reliability_best_effort()
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// Action status topics: reliable, transient local, keep last 1
/// (rcl_action's status default), so late joiners see the latest status.
pub fn action_status() -> QosProfile {
    reliable()
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}

/// Reliable, transient local, keep last 1: what robot_state_publisher
/// publishes `/robot_description` with, so a node started later still
/// gets the latest message. A reader needs it too: a volatile reader
/// would match but get only what is published after it joined.
pub fn latched() -> QosProfile {
    reliable()
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}

/// Set by SIGINT/SIGTERM: the commands' loops end cleanly (and print
/// their summaries) when it turns true.
pub fn stop_flag() -> Arc<AtomicBool> {
    static FLAG: std::sync::OnceLock<Arc<AtomicBool>> = std::sync::OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let f = flag.clone();
        if let Err(e) = ctrlc::set_handler(move || f.store(true, Ordering::SeqCst)) {
            tracing::warn!("cannot install the Ctrl-C handler: {e}");
        }
        flag
    })
    .clone()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn domain_ids_are_integers_up_to_232() {
        assert_eq!(parse_domain_id("0").unwrap(), 0);
        assert_eq!(parse_domain_id(" 42 ").unwrap(), 42);
        assert_eq!(parse_domain_id("232").unwrap(), 232);
        for bad in ["233", "-1", "abc", "1.5", ""] {
            let e = parse_domain_id(bad).unwrap_err();
            assert!(e.to_string().contains("ROS_DOMAIN_ID"), "{e}");
        }
    }

    #[test]
    fn names_resolve_like_ros2() {
        let dds = |n: &str| {
            resolve_name(n, "nik_ik").unwrap().to_dds_name(
                "rt",
                &NodeName::new("/", "nik_ik").unwrap(),
                "",
            )
        };
        assert_eq!(dds("~/target"), "rt/nik_ik/target");
        assert_eq!(dds("/joint_states"), "rt/joint_states");
        assert_eq!(dds("joint_states"), "rt/joint_states");
        assert_eq!(
            dds("/joint_trajectory_controller/joint_trajectory"),
            "rt/joint_trajectory_controller/joint_trajectory"
        );
        assert!(resolve_name("/bad//name", "n").is_err());
        assert!(resolve_name("/9lives", "n").is_err());
    }
}
