//! The twin as an OPC UA server (`--control opcua`, crate `async-opcua`;
//! docs/plc.md): one object `Crane` whose variables are the PLC symbols of
//! [`super::plc::SYMBOLS`] under their names without the `GVL_Twin.` prefix
//! (Double, Boolean, UInt32 and their arrays), the inputs writable. Each PLC
//! cycle the twin writes the state into the outputs (clients' subscriptions
//! are notified) and reads the inputs the clients wrote; the pacing,
//! heartbeat, watchdog and checks are the ADS link's ([`PlcCycle`]).
//!
//! Endpoints: security None (tests, a closed network) and Basic256Sha256
//! Sign&Encrypt with the server's own certificate, made on the first run in
//! the PKI folder. Anonymous clients read; they write only with
//! `--opcua-allow-anonymous-write`; a user of `--opcua-user NAME:PASSWORD`
//! writes.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result, anyhow};
use opcua::server::address_space::{
    AccessLevel, AddressSpace, NodeType, ObjectBuilder, VariableBuilder,
};
use opcua::server::authenticator::{AuthManager, DefaultAuthenticator, Password, UserToken};
use opcua::server::diagnostics::NamespaceMetadata;
use opcua::server::node_manager::memory::{SimpleNodeManager, simple_node_manager};
use opcua::server::{
    ANONYMOUS_USER_TOKEN_ID, ServerBuilder, ServerEndpoint, ServerHandle, ServerUserToken,
    SubscriptionCache,
};
use opcua::types::{
    DataEncoding, DataTypeId, DataValue, NodeId, NumericRange, ObjectId, ObjectTypeId,
    QualifiedName, TimestampsToReturn, UserTokenPolicy, Variant,
};

use super::control::Pacer;
use super::plc::{
    Dir, Inputs, PlcCycle, PlcSettings, SYMBOLS, TOOL_POINT_KEYS, Timing, output_values,
};
use super::{StateMsg, ToolPointMsg, VALVES};

/// The server's namespace.
pub const NAMESPACE_URI: &str = "urn:cranetwin";
/// The user token id of `--opcua-user`.
const USER_TOKEN_ID: &str = "cranetwin_user";

/// `--control opcua` settings.
#[derive(Debug, Clone)]
pub struct OpcUaConfig {
    /// `opc.tcp://HOST:PORT` the server listens at.
    pub endpoint: String,
    /// Anonymous clients may write the inputs.
    pub allow_anonymous_write: bool,
    /// A user that may write: (name, password).
    pub user: Option<(String, String)>,
    /// Where the server's certificate and the trusted clients' live.
    pub pki_dir: PathBuf,
    /// Pacing, cycle, watchdog.
    pub plc: PlcSettings,
}

/// `opc.tcp://HOST:PORT` → (host, port).
fn parse_endpoint(url: &str) -> Result<(String, u16)> {
    let bad = || {
        anyhow!(
            "--opcua-endpoint `{}`: expected opc.tcp://HOST:PORT (e.g. opc.tcp://0.0.0.0:4840)",
            crate::output::escape(url)
        )
    };
    let rest = url.strip_prefix("opc.tcp://").ok_or_else(bad)?;
    let rest = rest.trim_end_matches('/');
    let (host, port) = rest.rsplit_once(':').ok_or_else(bad)?;
    let port: u16 = port.parse().map_err(|_| bad())?;
    if host.is_empty() {
        return Err(bad());
    }
    Ok((host.trim_matches(['[', ']']).to_string(), port))
}

/// Anonymous clients read everything and write only when allowed.
struct CraneAuth {
    inner: DefaultAuthenticator,
    anonymous_write: bool,
}

#[async_trait::async_trait]
impl AuthManager for CraneAuth {
    async fn authenticate_anonymous_token(
        &self,
        endpoint: &ServerEndpoint,
    ) -> Result<(), opcua::types::Error> {
        self.inner.authenticate_anonymous_token(endpoint).await
    }

    async fn authenticate_username_identity_token(
        &self,
        endpoint: &ServerEndpoint,
        username: &str,
        password: &Password,
    ) -> Result<UserToken, opcua::types::Error> {
        self.inner
            .authenticate_username_identity_token(endpoint, username, password)
            .await
    }

    fn effective_user_access_level(
        &self,
        token: &UserToken,
        user_access_level: AccessLevel,
        _node_id: &NodeId,
    ) -> AccessLevel {
        if token.is_anonymous() && !self.anonymous_write {
            user_access_level - AccessLevel::CURRENT_WRITE
        } else {
            user_access_level
        }
    }

    fn user_token_policies(&self, endpoint: &ServerEndpoint) -> Vec<UserTokenPolicy> {
        self.inner.user_token_policies(endpoint)
    }
}

/// One variable of the `Crane` object.
struct Node {
    spec: usize,
    id: NodeId,
}

/// The twin's end of its OPC UA server.
pub struct OpcUaLink {
    config: OpcUaConfig,
    handle: ServerHandle,
    manager: Arc<SimpleNodeManager>,
    subscriptions: Arc<SubscriptionCache>,
    inputs: Vec<Node>,
    outputs: Vec<Node>,
    server: Option<std::thread::JoinHandle<()>>,
    cycle_steps: u64,
    cycle: PlcCycle,
    /// The value of the wrong type last warned of.
    wrong: Option<String>,
    /// Values of the wrong type not taken (once per new one).
    refused: u64,
}

/// The OPC UA value of a symbol's initial (zero) value.
fn zero(plc_type: &str, size: usize) -> (Variant, NodeId, Option<u32>) {
    let t = plc_type.to_ascii_uppercase();
    if t.ends_with("OF BOOL") {
        (
            Variant::from(vec![false; size]),
            DataTypeId::Boolean.into(),
            Some(size as u32),
        )
    } else if t.ends_with("OF LREAL") {
        (
            Variant::from(vec![0.0f64; size / 8]),
            DataTypeId::Double.into(),
            Some((size / 8) as u32),
        )
    } else if t == "UDINT" {
        (Variant::from(0u32), DataTypeId::UInt32.into(), None)
    } else {
        (Variant::from(0.0f64), DataTypeId::Double.into(), None)
    }
}

/// A variable's current value in the address space.
fn value_of(space: &AddressSpace, id: &NodeId) -> Option<Variant> {
    match space.find(id) {
        Some(NodeType::Variable(v)) => {
            v.value(
                TimestampsToReturn::Neither,
                &NumericRange::None,
                &DataEncoding::Binary,
                0.0,
            )
            .value
        }
        _ => None,
    }
}

/// The elements of an array value, each taken by `element`; `None` when it
/// is not an array or an element is of another type.
fn array<T>(v: &Variant, element: impl Fn(&Variant) -> Option<T>) -> Option<Vec<T>> {
    match v {
        Variant::Array(a) => a.values.iter().map(element).collect(),
        _ => None,
    }
}

fn doubles(v: &Variant) -> Option<Vec<f64>> {
    array(v, |x| match x {
        Variant::Double(d) => Some(*d),
        _ => None,
    })
}

fn booleans(v: &Variant) -> Option<Vec<bool>> {
    array(v, |x| match x {
        Variant::Boolean(b) => Some(*b),
        _ => None,
    })
}

fn uint(v: &Variant) -> Option<u32> {
    match v {
        Variant::UInt32(x) => Some(*x),
        _ => None,
    }
}

impl OpcUaLink {
    /// Starts the server (its own thread and runtime) with the `Crane`
    /// object; fails, naming the endpoint, when it cannot listen there.
    pub fn open(config: OpcUaConfig) -> Result<Self> {
        let (host, port) = parse_endpoint(&config.endpoint)?;
        let cycle_steps = config.plc.cycle_steps("--opcua-cycle-ms")?;
        // the port is checked here, so that a taken one is an error now, not
        // a log line of the server's thread
        std::net::TcpListener::bind((host.as_str(), port))
            .with_context(|| {
                format!(
                    "OPC UA: cannot listen at {} (in use, or not this machine's address?)",
                    crate::output::escape(&config.endpoint)
                )
            })
            .map(drop)?;
        std::fs::create_dir_all(&config.pki_dir).with_context(|| {
            format!(
                "OPC UA: cannot create the PKI folder {}",
                config.pki_dir.display()
            )
        })?;
        let mut tokens = vec![ANONYMOUS_USER_TOKEN_ID.to_string()];
        let mut users = BTreeMap::new();
        if let Some((name, pass)) = &config.user {
            tokens.push(USER_TOKEN_ID.to_string());
            users.insert(
                USER_TOKEN_ID.to_string(),
                ServerUserToken::user_pass(name.as_str(), pass.as_str()),
            );
        }
        let mut builder = ServerBuilder::new()
            .application_name("cranetwin")
            .application_uri("urn:cranetwin:server")
            .product_uri("urn:cranetwin")
            .host(host.clone())
            .port(port)
            .pki_dir(&config.pki_dir)
            .create_sample_keypair(true)
            .certificate_path("own/cert.der")
            .private_key_path("private/private.pem")
            // a client's certificate is trusted on first contact (the PKI
            // folder's trusted/ holds it; remove it there to revoke)
            .trust_client_certs(true)
            .discovery_urls(vec![config.endpoint.clone()])
            .add_endpoint("none", ServerEndpoint::new_none("/", &tokens))
            .add_endpoint(
                "basic256sha256",
                ServerEndpoint::new_basic256sha256_sign_encrypt("/", &tokens),
            )
            .with_authenticator(Arc::new(CraneAuth {
                inner: DefaultAuthenticator::new(users.clone()),
                anonymous_write: config.allow_anonymous_write,
            }))
            .with_node_manager(simple_node_manager(
                NamespaceMetadata {
                    namespace_uri: NAMESPACE_URI.to_owned(),
                    ..Default::default()
                },
                "cranetwin",
            ))
            .diagnostics_enabled(false);
        for (k, u) in users {
            builder = builder.add_user_token(k, u);
        }
        // a client may sample and be told of every cycle's state (the
        // default's 100 ms would hide all but every tenth of a 10 ms cycle)
        let limits = &mut builder.limits_mut().subscriptions;
        limits.min_publishing_interval_ms = 1.0;
        limits.min_sampling_interval_ms = 0.0;
        // and queue a second of them at a 1 ms cycle between its publishes
        limits.max_monitored_item_queue_size = 1000;
        // the server's tasks are spawned as it is built: inside its runtime,
        // which then runs on the server's own thread
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .context("OPC UA: cannot start the server's runtime")?;
        let (server, handle) = {
            let _inside = runtime.enter();
            builder
                .build()
                .map_err(|e| anyhow!("OPC UA: cannot build the server: {e}"))?
        };
        let manager = handle
            .node_managers()
            .get_of_type::<SimpleNodeManager>()
            .ok_or_else(|| anyhow!("OPC UA: the node manager is missing"))?;
        let ns = handle
            .get_namespace_index(NAMESPACE_URI)
            .ok_or_else(|| anyhow!("OPC UA: the namespace {NAMESPACE_URI} is missing"))?;
        let subscriptions = handle.subscriptions().clone();
        let mut inputs = Vec::new();
        let mut outputs = Vec::new();
        {
            let mut space = manager.address_space().write();
            let crane = NodeId::new(ns, "Crane");
            ObjectBuilder::new(&crane, QualifiedName::new(ns, "Crane"), "Crane")
                .organized_by(ObjectId::ObjectsFolder)
                .has_type_definition(ObjectTypeId::BaseObjectType)
                .insert(&mut *space);
            for (i, s) in SYMBOLS.iter().enumerate() {
                let tool = TOOL_POINT_KEYS.contains(&s.key);
                // forces mode is the ADS link's; tool points with a controller
                if s.key == "force" || (tool && !config.plc.tool_point.controller) {
                    continue;
                }
                let name = s.name.trim_start_matches("GVL_Twin.");
                let id = NodeId::new(ns, name);
                let (value, data_type, len) = zero(s.plc_type, s.size);
                let mut v = VariableBuilder::new(&id, QualifiedName::new(ns, name), name)
                    .data_type(data_type)
                    .value(value)
                    .component_of(crane.clone())
                    .has_type_definition(opcua::types::VariableTypeId::BaseDataVariableType);
                if let Some(n) = len {
                    v = v.value_rank(1).array_dimensions(&[n]);
                } else {
                    v = v.value_rank(-1);
                }
                let access = match s.dir {
                    Dir::FromPlc => AccessLevel::CURRENT_READ | AccessLevel::CURRENT_WRITE,
                    Dir::ToPlc => AccessLevel::CURRENT_READ,
                };
                v.access_level(access)
                    .user_access_level(access)
                    .insert(&mut *space);
                match s.dir {
                    Dir::FromPlc => inputs.push(Node { spec: i, id }),
                    Dir::ToPlc => outputs.push(Node { spec: i, id }),
                }
            }
        }
        let endpoint = config.endpoint.clone();
        let server = std::thread::Builder::new()
            .name("opcua-server".into())
            .spawn(move || {
                if let Err(e) = runtime.block_on(server.run()) {
                    tracing::error!("OPC UA server at {endpoint}: {e}");
                }
            })
            .context("OPC UA: cannot start the server's thread")?;
        let timing = Timing {
            protocol: "OPC UA",
            peer: config.endpoint.clone(),
            settings: config.plc.clone(),
        };
        let mut link = Self {
            handle,
            manager,
            subscriptions,
            inputs,
            outputs,
            server: Some(server),
            cycle_steps,
            cycle: PlcCycle::new(timing),
            wrong: None,
            refused: 0,
            config,
        };
        let (now, _) = read_inputs(&link.manager, &link.inputs, None);
        link.cycle.start_at(now.heartbeat);
        Ok(link)
    }
}

/// The OPC UA type a symbol's variable holds, for the messages.
fn type_name(plc_type: &str, size: usize) -> String {
    match zero(plc_type, size) {
        (Variant::Array(a), _, Some(n)) => match a.values.first() {
            Some(Variant::Boolean(_)) => format!("Boolean[{n}]"),
            _ => format!("Double[{n}]"),
        },
        (Variant::UInt32(_), _, _) => "UInt32".into(),
        _ => "Double".into(),
    }
}

/// What a value holds, for the messages.
fn held(v: Option<&Variant>) -> String {
    match v {
        None | Some(Variant::Empty) => "no value".into(),
        Some(Variant::Array(a)) => format!("{:?}[{}]", a.value_type, a.values.len()),
        Some(v) => v
            .scalar_type_id()
            .map_or("a value".into(), |t| format!("{t:?}")),
    }
}

/// The inputs as the clients last wrote them, under one read lock of the
/// address space (a client's Write request is applied whole under its write
/// lock, so a cycle never sees half of one). The server takes a scalar of
/// another type or an array of another length (its type check is lenient
/// there), so each value is checked here: one that does not fit is not taken
/// (a heartbeat keeps `heartbeat`, the last valid commands stay) and named
/// in the second value.
fn read_inputs(
    manager: &SimpleNodeManager,
    nodes: &[Node],
    heartbeat: Option<u32>,
) -> (Inputs, Option<String>) {
    let space = manager.address_space().read();
    let mut inputs = Inputs {
        enables: [true; VALVES],
        heartbeat,
        ..Inputs::default()
    };
    let mut tool = ToolPointMsg {
        layout_version: super::LAYOUT_VERSION,
        ..ToolPointMsg::default()
    };
    let mut any_tool = false;
    let mut wrong = None;
    for n in nodes {
        let v = value_of(&space, &n.id);
        let spec = &SYMBOLS[n.spec];
        let three = |v: &Variant| doubles(v).filter(|d| d.len() == 3);
        let fits = match (spec.key, v.as_ref()) {
            (_, None) => false,
            ("valve_cmd", Some(v)) => match doubles(v).filter(|d| d.len() == VALVES) {
                Some(d) => {
                    inputs.valves.copy_from_slice(&d);
                    true
                }
                None => {
                    // the cycle's check refuses it whole (the last valid commands stay)
                    inputs.valves = [f64::NAN; VALVES];
                    false
                }
            },
            ("valve_enable", Some(v)) => match booleans(v).filter(|b| b.len() == VALVES) {
                Some(b) => {
                    inputs.enables.copy_from_slice(&b);
                    true
                }
                None => {
                    inputs.valves = [f64::NAN; VALVES];
                    false
                }
            },
            ("heartbeat", Some(v)) => uint(v).map(|h| inputs.heartbeat = Some(h)).is_some(),
            ("tool_mode", Some(v)) => {
                any_tool = true;
                tool.mode = uint(v).unwrap_or(u32::MAX);
                uint(v).is_some()
            }
            ("tool_frame", Some(v)) => {
                tool.frame = uint(v).unwrap_or(u32::MAX);
                uint(v).is_some()
            }
            ("tool_target", Some(v)) => match three(v) {
                Some(d) => {
                    tool.position_m.copy_from_slice(&d);
                    true
                }
                None => {
                    tool.position_m = [f64::NAN; 3];
                    false
                }
            },
            ("tool_target_vel", Some(v)) => match three(v) {
                Some(d) => {
                    tool.velocity_m_s.copy_from_slice(&d);
                    true
                }
                None => {
                    tool.velocity_m_s = [f64::NAN; 3];
                    false
                }
            },
            _ => true,
        };
        if !fits && wrong.is_none() {
            let name = spec.name.trim_start_matches("GVL_Twin.");
            wrong = Some(format!(
                "Crane.{name} holds {}, not the {} it takes",
                held(v.as_ref()),
                type_name(spec.plc_type, spec.size)
            ));
        }
    }
    inputs.tool = any_tool.then_some(tool);
    (inputs, wrong)
}

impl Drop for OpcUaLink {
    fn drop(&mut self) {
        self.handle.cancel();
        if let Some(t) = self.server.take() {
            let _ = t.join();
        }
    }
}

impl super::Link for OpcUaLink {
    fn state_first(&self) -> bool {
        true
    }

    fn state_due(&self, step: u64) -> bool {
        step.is_multiple_of(self.cycle_steps)
    }

    fn commands(&mut self, step: u64, t: f64) -> Result<[f64; VALVES]> {
        if step.is_multiple_of(self.cycle_steps) {
            // a read of the address space under its lock: it cannot fail
            let (manager, nodes) = (&self.manager, &self.inputs);
            let heartbeat = self.cycle.heartbeat();
            let mut wrong = None;
            self.cycle.take(t, || {
                let (inputs, w) = read_inputs(manager, nodes, heartbeat);
                wrong = w;
                Ok(inputs)
            })?;
            if wrong.is_some() && wrong != self.wrong {
                self.refused += 1;
                tracing::warn!(
                    "OPC UA: {} at t = {t} s: not taken (the last valid value stays)",
                    wrong.as_deref().unwrap_or_default()
                );
            }
            self.wrong = wrong;
        }
        Ok(self.cycle.in_force())
    }

    fn take_tool_point(&mut self) -> Option<crate::control::Remote> {
        self.cycle.take_tool_point()
    }

    fn rejected(&self) -> u64 {
        self.cycle.rejected() + self.refused
    }

    fn in_force(&self) -> [f64; VALVES] {
        self.cycle.in_force()
    }

    fn publish_state(&mut self, msg: StateMsg) -> Result<()> {
        if !msg.step.is_multiple_of(self.cycle_steps) {
            return Ok(());
        }
        let began = Instant::now();
        // the table's types are written in capitals (`ARRAY [0..2] OF LREAL`)
        let values = self.outputs.iter().map(|n| {
            let s = &SYMBOLS[n.spec];
            let v = output_values(s.key, &msg);
            let variant = if s.plc_type.starts_with("ARRAY") {
                Variant::from(v)
            } else {
                Variant::from(v.first().copied().unwrap_or(0.0))
            };
            (&n.id, None, DataValue::new_now(variant))
        });
        self.manager
            .set_values(&self.subscriptions, values)
            .map_err(|e| anyhow!("OPC UA: writing the state failed: {e}"))?;
        self.cycle.wrote(began);
        Ok(())
    }

    fn pace(&mut self, step: u64) {
        self.cycle.pace(step);
    }

    fn is_realtime(&self) -> bool {
        self.cycle.is_realtime()
    }

    fn pacer(&self) -> &Pacer {
        self.cycle.pacer()
    }

    fn report(&self) -> Vec<String> {
        let mut line = self
            .cycle
            .report(self.cycle_steps, "state write + input read");
        if self.config.plc.tool_point.controller {
            line.push_str(&format!(
                "; tool-point variables in use, {} request(s) refused",
                self.cycle.rejected()
            ));
        }
        if self.refused > 0 {
            line.push_str(&format!(
                "; {} value(s) of the wrong type or length not taken",
                self.refused
            ));
        }
        vec![line]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_parse_and_bad_ones_are_refused() {
        assert_eq!(
            parse_endpoint("opc.tcp://0.0.0.0:4840").expect("ok"),
            ("0.0.0.0".to_string(), 4840)
        );
        assert_eq!(
            parse_endpoint("opc.tcp://localhost:4855/").expect("ok"),
            ("localhost".to_string(), 4855)
        );
        for bad in [
            "tcp://x:1",
            "opc.tcp://x",
            "opc.tcp://:4840",
            "opc.tcp://x:99999",
        ] {
            let e = parse_endpoint(bad).expect_err(bad).to_string();
            assert!(e.contains("opc.tcp://HOST:PORT"), "{bad}: {e}");
        }
    }
}
