//! Opening the public services with the settings both ends must agree on, and
//! the controller's end of them (for Rust clients, tests and benchmarks).

use anyhow::{Result, anyhow};
use iceoryx2::prelude::*;

use super::{CommandMsg, EventMsg, StateMsg, service_name, validate_instance};

/// A publish-subscribe service factory of the `ipc` type.
pub type Factory<T> =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, ()>;
type Sub<T> = iceoryx2::port::subscriber::Subscriber<ipc::Service, T, ()>;
type Pub<T> = iceoryx2::port::publisher::Publisher<ipc::Service, T, ()>;

/// A node with an explicit default config (no config-file search).
pub fn node() -> Result<Node<ipc::Service>> {
    NodeBuilder::new()
        .config(&iceoryx2::config::Config::default())
        .create::<ipc::Service>()
        .map_err(|e| anyhow!("cannot create the iceoryx2 node: {e:?}"))
}

/// iceoryx2's root folder for the configuration [`node`] uses (its services'
/// and nodes' records live there; `/tmp/iceoryx2/` by default).
pub fn root_dir() -> std::path::PathBuf {
    let config = iceoryx2::config::Config::default();
    std::path::PathBuf::from(config.global.root_path().to_string())
}

/// Opens or creates `cranetwin/INSTANCE/TOPIC` with the documented settings:
/// subscriber buffers of 64, history 1 (events: 16).
pub fn open<T: std::fmt::Debug + ZeroCopySend + 'static>(
    node: &Node<ipc::Service>,
    instance: &str,
    topic: &str,
) -> Result<Factory<T>> {
    validate_instance(instance).map_err(|e| anyhow!(e))?;
    let name: ServiceName = service_name(instance, topic)
        .as_str()
        .try_into()
        .map_err(|e| anyhow!("bad service name: {e:?}"))?;
    node.service_builder(&name)
        .publish_subscribe::<T>()
        .subscriber_max_buffer_size(64)
        .history_size(if topic == "events" { 16 } else { 1 })
        .open_or_create()
        .map_err(|e| anyhow!("cannot open the {topic} service: {e:?}"))
}

/// The controller's end: publishes commands, reads state and events.
pub struct Controller {
    _node: Node<ipc::Service>,
    commands: Pub<CommandMsg>,
    state: Sub<StateMsg>,
    events: Sub<EventMsg>,
}

impl Controller {
    /// Connects to an instance's services (creating them if the twin is not up yet).
    pub fn connect(instance: &str) -> Result<Self> {
        let node = node()?;
        let commands = open::<CommandMsg>(&node, instance, "commands")?
            .publisher_builder()
            .create()
            .map_err(|e| anyhow!("cannot publish commands: {e:?}"))?;
        let state = open::<StateMsg>(&node, instance, "state")?
            .subscriber_builder()
            .create()
            .map_err(|e| anyhow!("cannot subscribe to the state: {e:?}"))?;
        let events = open::<EventMsg>(&node, instance, "events")?
            .subscriber_builder()
            .create()
            .map_err(|e| anyhow!("cannot subscribe to events: {e:?}"))?;
        Ok(Self {
            _node: node,
            commands,
            state,
            events,
        })
    }

    /// Sends a command.
    pub fn send(&self, msg: CommandMsg) -> Result<()> {
        let sample = self
            .commands
            .loan_uninit()
            .map_err(|e| anyhow!("loan: {e:?}"))?;
        sample
            .write_payload(msg)
            .send()
            .map_err(|e| anyhow!("send: {e:?}"))?;
        Ok(())
    }

    /// The next state message, if one is waiting.
    pub fn state(&self) -> Result<Option<StateMsg>> {
        Ok(self
            .state
            .receive()
            .map_err(|e| anyhow!("receive: {e:?}"))?
            .map(|s| *s))
    }

    /// The next event, if one is waiting.
    pub fn event(&self) -> Result<Option<EventMsg>> {
        Ok(self
            .events
            .receive()
            .map_err(|e| anyhow!("receive: {e:?}"))?
            .map(|s| *s))
    }
}
