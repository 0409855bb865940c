//! The planner's end of the connection: handshake, one request at a time, each with an id
//! and a deadline, and no second chance — after a lost connection, a timeout, a malformed
//! reply or an error that leaves the robot in an unknown state, the client refuses every
//! further command (a human looks at the robot before anything moves again).

use std::io::{self, Read};
use std::net::{SocketAddr, TcpStream, ToSocketAddrs};
use std::time::{Duration, Instant};

use super::frame::{FrameError, MAX_FRAME_BYTES, read_frame, write_frame};
use super::messages::{
    ErrorCode, PROTOCOL_NAME, PROTOCOL_VERSION, Reply, ReplyFrame, Request, RequestFrame,
};

/// How long the client may take to send the `stop` that follows a timeout (it does not
/// wait for the reply: the connection is closed right after).
const STOP_GRACE: Duration = Duration::from_secs(1);

/// Why talking to the robot side failed.
#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    /// The address does not resolve.
    #[error("cannot resolve robot address `{address}`: {reason}")]
    Resolve {
        /// The address.
        address: String,
        /// Why.
        reason: String,
    },
    /// No connection within the connect timeout, or it was refused.
    #[error("cannot connect to the robot at {address}: {source}")]
    Connect {
        /// The address.
        address: String,
        /// Why.
        #[source]
        source: io::Error,
    },
    /// The handshake failed (wrong protocol, version or token, or a strange answer).
    #[error("handshake with {address} failed: {reason}")]
    Handshake {
        /// The address.
        address: String,
        /// Why.
        reason: String,
    },
    /// No reply within the request's timeout; a stop was sent.
    #[error("`{command}` got no reply within {timeout_s:.3} s; stop sent, link closed")]
    Timeout {
        /// The request.
        command: &'static str,
        /// Its timeout.
        timeout_s: f64,
    },
    /// The connection broke while sending or waiting.
    #[error("connection to the robot lost during `{command}`: {source}")]
    ConnectionLost {
        /// The request.
        command: &'static str,
        /// What the socket said.
        #[source]
        source: FrameError,
    },
    /// The reply was not a valid frame of this protocol.
    #[error("malformed reply to `{command}`: {reason}")]
    Malformed {
        /// The request.
        command: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The robot side answered with an error.
    #[error("the robot side answered `{command}` with {}: {message}", code.name())]
    Remote {
        /// The request.
        command: &'static str,
        /// Its error code.
        code: ErrorCode,
        /// Its explanation.
        message: String,
    },
    /// The link was closed by an earlier failure; nothing more is sent.
    #[error("the robot link is closed since an earlier failure ({cause}); nothing was sent")]
    LinkDown {
        /// The failure that closed it.
        cause: String,
    },
}

/// Settings of a connection.
#[derive(Clone, Debug, PartialEq)]
pub struct ClientOptions {
    /// How long to wait for the connection and the handshake.
    pub connect_timeout: Duration,
    /// How long to wait for a reply (a trajectory's own duration is added to it).
    pub command_timeout: Duration,
    /// Shared token the server may require.
    pub token: Option<String>,
    /// Largest reply accepted, in bytes.
    pub max_frame_bytes: usize,
}

impl Default for ClientOptions {
    fn default() -> Self {
        Self {
            connect_timeout: Duration::from_secs(5),
            command_timeout: Duration::from_secs(60),
            token: None,
            max_frame_bytes: MAX_FRAME_BYTES,
        }
    }
}

/// What the server said in the handshake.
#[derive(Clone, Debug, PartialEq)]
pub struct ServerInfo {
    /// Its self-description.
    pub server: String,
    /// The robot's configuration values in wire order.
    pub joint_names: Vec<String>,
}

/// A connection to a robot-side server.
#[derive(Debug)]
pub struct RobotClient {
    stream: TcpStream,
    address: SocketAddr,
    options: ClientOptions,
    next_id: u64,
    server: ServerInfo,
    /// Why the link is closed, once it is.
    down: Option<String>,
}

impl RobotClient {
    /// Connects to `address` (`host:port`) and shakes hands.
    pub fn connect(address: &str, options: ClientOptions) -> Result<Self, ClientError> {
        let resolved = address
            .to_socket_addrs()
            .map_err(|e| ClientError::Resolve {
                address: address.into(),
                reason: e.to_string(),
            })?
            .next()
            .ok_or_else(|| ClientError::Resolve {
                address: address.into(),
                reason: "no addresses".into(),
            })?;
        let stream =
            TcpStream::connect_timeout(&resolved, options.connect_timeout).map_err(|source| {
                ClientError::Connect {
                    address: address.into(),
                    source,
                }
            })?;
        // Frames are small and request/reply: do not wait to batch them.
        let _ = stream.set_nodelay(true);
        let mut client = Self {
            stream,
            address: resolved,
            options,
            next_id: 1,
            server: ServerInfo {
                server: String::new(),
                joint_names: Vec::new(),
            },
            down: None,
        };
        let handshake = |reason: String| ClientError::Handshake {
            address: address.into(),
            reason,
        };
        let hello = Request::Hello {
            protocol: PROTOCOL_NAME.into(),
            version: PROTOCOL_VERSION,
            token: client.options.token.clone(),
            client: format!("imagine-tamp {}", env!("CARGO_PKG_VERSION")),
        };
        let timeout = client.options.connect_timeout;
        match client.call(hello, timeout) {
            Ok(Reply::Hello {
                protocol,
                version,
                server,
                joint_names,
            }) => {
                if protocol != PROTOCOL_NAME || version != PROTOCOL_VERSION {
                    client.close("protocol mismatch");
                    return Err(handshake(format!(
                        "the server speaks `{protocol}` version {version}; this client speaks `{PROTOCOL_NAME}` version {PROTOCOL_VERSION}"
                    )));
                }
                client.server = ServerInfo {
                    server,
                    joint_names,
                };
                Ok(client)
            }
            Ok(other) => Err(handshake(format!(
                "expected a hello reply, got `{}`",
                other.kind()
            ))),
            Err(e) => Err(handshake(e.to_string())),
        }
    }

    /// The server's handshake answer.
    pub fn server(&self) -> &ServerInfo {
        &self.server
    }

    /// The server's address.
    pub fn address(&self) -> SocketAddr {
        self.address
    }

    /// Why the link is closed, if it is.
    pub fn down(&self) -> Option<&str> {
        self.down.as_deref()
    }

    /// Sends `request` and waits up to `timeout` for its reply. An error reply comes back
    /// as [`ClientError::Remote`]; any failure except a `refused` or `unsupported` reply
    /// closes the link for good, after a `stop` when the connection still stands.
    pub fn call(&mut self, request: Request, timeout: Duration) -> Result<Reply, ClientError> {
        if let Some(cause) = &self.down {
            return Err(ClientError::LinkDown {
                cause: cause.clone(),
            });
        }
        let result = self.exchange(request, timeout);
        match &result {
            Ok(_) => {}
            Err(ClientError::Remote {
                code: ErrorCode::Refused | ErrorCode::Unsupported,
                ..
            }) => {}
            // The socket is gone: there is no one to tell.
            Err(e @ ClientError::ConnectionLost { .. }) => {
                let cause = e.to_string();
                self.close(&cause);
            }
            // The robot may be moving, or in a state the planner cannot know: stop it.
            Err(e) => {
                let cause = e.to_string();
                self.send_stop();
                self.close(&cause);
            }
        }
        result
    }

    fn exchange(&mut self, request: Request, timeout: Duration) -> Result<Reply, ClientError> {
        let command = request.kind();
        let id = self.next_id;
        self.next_id += 1;
        let frame = RequestFrame {
            id,
            timeout_ms: u64::try_from(timeout.as_millis()).unwrap_or(u64::MAX),
            body: request,
        };
        let payload = serde_json::to_vec(&frame).map_err(|e| ClientError::Malformed {
            command,
            reason: format!("cannot encode the request: {e}"),
        })?;
        // No deadline for a timeout too long to represent.
        let deadline = Instant::now().checked_add(timeout);
        let _ = self
            .stream
            .set_write_timeout(Some(timeout.max(Duration::from_millis(1))));
        write_frame(&mut self.stream, &payload, self.options.max_frame_bytes).map_err(
            |source| match source {
                FrameError::TimedOut => ClientError::Timeout {
                    command,
                    timeout_s: timeout.as_secs_f64(),
                },
                source => ClientError::ConnectionLost { command, source },
            },
        )?;
        let mut reader = DeadlineReader {
            stream: &mut self.stream,
            deadline,
        };
        let bytes =
            read_frame(&mut reader, self.options.max_frame_bytes).map_err(
                |source| match source {
                    FrameError::TimedOut => ClientError::Timeout {
                        command,
                        timeout_s: timeout.as_secs_f64(),
                    },
                    FrameError::TooLarge { .. } | FrameError::Empty => ClientError::Malformed {
                        command,
                        reason: source.to_string(),
                    },
                    source => ClientError::ConnectionLost { command, source },
                },
            )?;
        let reply =
            decode_reply(&bytes).map_err(|reason| ClientError::Malformed { command, reason })?;
        if reply.id != id {
            return Err(ClientError::Malformed {
                command,
                reason: format!("reply id {} answers no request (expected {id})", reply.id),
            });
        }
        match reply.body {
            Reply::Error { code, message } => Err(ClientError::Remote {
                command,
                code,
                message,
            }),
            body => Ok(body),
        }
    }

    /// Tells the robot to stop; failures are ignored (the link is being closed anyway).
    fn send_stop(&mut self) {
        let id = self.next_id;
        self.next_id += 1;
        let frame = RequestFrame {
            id,
            timeout_ms: STOP_GRACE.as_millis() as u64,
            body: Request::Stop,
        };
        if let Ok(payload) = serde_json::to_vec(&frame) {
            let _ = self.stream.set_write_timeout(Some(STOP_GRACE));
            let _ = write_frame(&mut self.stream, &payload, self.options.max_frame_bytes);
        }
    }

    fn close(&mut self, cause: &str) {
        if self.down.is_none() {
            self.down = Some(cause.to_owned());
        }
        let _ = self.stream.shutdown(std::net::Shutdown::Both);
    }
}

/// Parses a reply frame's payload; the message says what is wrong.
pub fn decode_reply(bytes: &[u8]) -> Result<ReplyFrame, String> {
    serde_json::from_slice(bytes).map_err(|e| format!("not a reply frame: {e}"))
}

/// Reads from a socket, failing with `TimedOut` once `deadline` has passed (each read waits
/// only for what is left; no deadline: waits as long as it takes).
struct DeadlineReader<'a> {
    stream: &'a mut TcpStream,
    deadline: Option<Instant>,
}

impl Read for DeadlineReader<'_> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let left = match self.deadline {
            Some(deadline) => {
                let left = deadline.saturating_duration_since(Instant::now());
                if left.is_zero() {
                    return Err(io::Error::new(io::ErrorKind::TimedOut, "deadline passed"));
                }
                Some(left)
            }
            None => None,
        };
        self.stream.set_read_timeout(left)?;
        self.stream.read(buf)
    }
}
