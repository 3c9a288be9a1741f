//! `harness run --live [ADDR]`: the recording's channels served live over the Foxglove
//! WebSocket protocol (the `foxglove` SDK's server), so Foxglove shows the hand moving
//! while a scenario runs at the bench.
//!
//! The channels are the recording's ([`recorder::channel_specs`]: the same topics, schema
//! names, protobuf descriptors and JSON Schemas as the MCAP file), advertised once when the
//! server starts and kept for every scenario of the run; each message goes out with the
//! bytes and log time the recorder writes to the file ([`recorder::Tap`]), so what Foxglove
//! shows live is what the recording plays back. Live is best effort: a slow client loses
//! messages (the server's backlog), the recording does not.

use std::collections::HashMap;
use std::sync::{Arc, OnceLock};

use foxglove::{
    ChannelBuilder, Context, PartialMetadata, RawChannel, Schema, WebSocketServer,
    WebSocketServerHandle,
};

/// Where `--live` listens when given no address: Foxglove's default connection.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8765";

/// Messages kept per client while it is slower than the run.
const BACKLOG_MESSAGES: usize = 4096;

/// Why the live view could not start.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    /// Not `HOST:PORT`.
    #[error(
        "--live {0}: give HOST:PORT (e.g. {DEFAULT_ADDR}, or 0.0.0.0:8765 to be seen from other machines)"
    )]
    Address(String),
    /// The server could not listen there.
    #[error(
        "--live {addr}: cannot listen ({reason}); is the port taken? pick another, e.g. --live 127.0.0.1:8766"
    )]
    Bind {
        /// The address.
        addr: String,
        /// What the server said.
        reason: String,
    },
    /// A channel was refused (a bug: the recorder's channels are fixed).
    #[error("live view: channel {topic}: {reason}")]
    Channel {
        /// Its topic.
        topic: String,
        /// What the SDK said.
        reason: String,
    },
    /// `serve` was called twice.
    #[error("the live view is already being served")]
    AlreadyServing,
}

/// The running server and its channels by topic.
pub struct LiveServer {
    host: String,
    channels: Arc<HashMap<String, Arc<RawChannel>>>,
    handle: WebSocketServerHandle,
    _context: Arc<Context>,
}

impl std::fmt::Debug for LiveServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveServer")
            .field("port", &self.handle.port())
            .field("channels", &self.channels.len())
            .finish_non_exhaustive()
    }
}

impl LiveServer {
    /// Starts the server on `addr` (`HOST:PORT`; port 0 picks a free one) with every
    /// channel a recording can write.
    ///
    /// # Errors
    /// [`LiveError::Address`] for an address that is not `HOST:PORT`, [`LiveError::Bind`]
    /// when it cannot listen there.
    pub fn start(addr: &str) -> Result<Self, LiveError> {
        let (host, port) = addr
            .rsplit_once(':')
            .and_then(|(h, p)| {
                Some((
                    h.trim_start_matches('[').trim_end_matches(']'),
                    p.parse::<u16>().ok()?,
                ))
            })
            .filter(|(h, _)| !h.is_empty())
            .ok_or_else(|| LiveError::Address(addr.to_string()))?;
        let context = Context::new();
        let mut channels = HashMap::new();
        for spec in recorder::channel_specs() {
            let schema = Schema::new(spec.schema_name, spec.schema_encoding, spec.schema);
            let channel = ChannelBuilder::new(&spec.topic)
                .message_encoding(spec.message_encoding)
                .schema(schema)
                .context(&context)
                .build_raw()
                .map_err(|e| LiveError::Channel {
                    topic: spec.topic.clone(),
                    reason: e.to_string(),
                })?;
            channels.insert(spec.topic, channel);
        }
        let handle = WebSocketServer::new()
            .name(concat!("effector-hil harness ", env!("CARGO_PKG_VERSION")))
            .bind(host, port)
            .context(&context)
            .message_backlog_size(BACKLOG_MESSAGES)
            .start_blocking()
            .map_err(|e| LiveError::Bind {
                addr: addr.to_string(),
                reason: e.to_string(),
            })?;
        Ok(Self {
            host: host.to_string(),
            channels: Arc::new(channels),
            handle,
            _context: context,
        })
    }

    /// The port it listens on.
    pub fn port(&self) -> u16 {
        self.handle.port()
    }

    /// Where a client connects: `ws://HOST:PORT` (the port it got, for port 0).
    pub fn url(&self) -> String {
        format!("ws://{}:{}", self.host, self.port())
    }

    /// A tap for one recording: its messages go out on the server's channels.
    pub fn tap(&self) -> Box<dyn recorder::Tap> {
        Box::new(LiveTap {
            channels: Arc::clone(&self.channels),
        })
    }
}

/// Forwards a recording's messages to the live channels.
struct LiveTap {
    channels: Arc<HashMap<String, Arc<RawChannel>>>,
}

impl recorder::Tap for LiveTap {
    fn message(&mut self, topic: &str, t_ns: u64, data: &[u8]) {
        if let Some(channel) = self.channels.get(topic) {
            channel.log_with_meta(
                data,
                PartialMetadata {
                    log_time: Some(t_ns),
                },
            );
        }
    }
}

static LIVE: OnceLock<LiveServer> = OnceLock::new();

/// Starts the live view for this process: every recording made from now on is also served
/// ([`tap`]).
///
/// # Errors
/// As [`LiveServer::start`]; [`LiveError::AlreadyServing`] the second time.
pub fn serve(addr: &str) -> Result<&'static LiveServer, LiveError> {
    if LIVE.get().is_some() {
        return Err(LiveError::AlreadyServing);
    }
    let server = LiveServer::start(addr)?;
    LIVE.set(server).map_err(|_| LiveError::AlreadyServing)?;
    LIVE.get().ok_or(LiveError::AlreadyServing)
}

/// The live view's tap for a new recording, while [`serve`] runs.
pub fn tap() -> Option<Box<dyn recorder::Tap>> {
    LIVE.get().map(LiveServer::tap)
}
