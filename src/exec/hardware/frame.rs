//! Frames on the wire: a 4-byte big-endian payload length, then that many bytes of UTF-8
//! JSON. The length is checked against a limit before anything is allocated, so a peer
//! cannot make either end reserve more than the limit.

use std::io::{self, Read, Write};

/// Largest payload either end accepts by default (16 MiB): a 640 × 480 capture (RGB, depth,
/// mask, base64-encoded) fits about three times over.
pub const MAX_FRAME_BYTES: usize = 16 * 1024 * 1024;

/// Bytes of the length prefix.
pub const HEADER_BYTES: usize = 4;

/// Why a frame could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum FrameError {
    /// The peer closed the connection cleanly between frames.
    #[error("the peer closed the connection")]
    Closed,
    /// The connection ended inside a frame.
    #[error("the connection ended inside a frame ({received} of {expected} bytes received)")]
    Truncated {
        /// Bytes of the frame (header included) that arrived.
        received: usize,
        /// Bytes the frame needed.
        expected: usize,
    },
    /// The header announces a payload over the limit; nothing was allocated for it.
    #[error("frame of {length} bytes exceeds the limit of {limit} bytes")]
    TooLarge {
        /// The announced payload length.
        length: usize,
        /// The accepted maximum.
        limit: usize,
    },
    /// The header announces an empty payload (never valid JSON).
    #[error("empty frame")]
    Empty,
    /// No byte arrived before the deadline.
    #[error("timed out waiting for data")]
    TimedOut,
    /// Reading or writing the socket failed.
    #[error("i/o error: {0}")]
    Io(#[source] io::Error),
}

impl FrameError {
    fn from_io(e: io::Error) -> Self {
        match e.kind() {
            io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut => FrameError::TimedOut,
            _ => FrameError::Io(e),
        }
    }
}

/// Writes one frame holding `payload`; refuses payloads over `limit` (or empty ones).
pub fn write_frame(writer: &mut dyn Write, payload: &[u8], limit: usize) -> Result<(), FrameError> {
    if payload.is_empty() {
        return Err(FrameError::Empty);
    }
    let length = u32::try_from(payload.len())
        .ok()
        .filter(|&n| n as usize <= limit)
        .ok_or(FrameError::TooLarge {
            length: payload.len(),
            limit,
        })?;
    writer
        .write_all(&length.to_be_bytes())
        .and_then(|()| writer.write_all(payload))
        .and_then(|()| writer.flush())
        .map_err(FrameError::from_io)
}

/// Reads one frame's payload. `Closed` when the stream ends before the first header byte;
/// `TooLarge` as soon as the header announces more than `limit` bytes (the payload is not
/// read, and the stream is unusable afterwards).
pub fn read_frame(reader: &mut dyn Read, limit: usize) -> Result<Vec<u8>, FrameError> {
    let mut header = [0u8; HEADER_BYTES];
    let got = fill(reader, &mut header)?;
    if got == 0 {
        return Err(FrameError::Closed);
    }
    if got < HEADER_BYTES {
        return Err(FrameError::Truncated {
            received: got,
            expected: HEADER_BYTES,
        });
    }
    let length = u32::from_be_bytes(header) as usize;
    if length > limit {
        return Err(FrameError::TooLarge { length, limit });
    }
    if length == 0 {
        return Err(FrameError::Empty);
    }
    let mut payload = vec![0u8; length];
    let got = fill(reader, &mut payload)?;
    if got < length {
        return Err(FrameError::Truncated {
            received: HEADER_BYTES + got,
            expected: HEADER_BYTES + length,
        });
    }
    Ok(payload)
}

/// Reads until `buffer` is full or the stream ends; returns the bytes read.
fn fill(reader: &mut dyn Read, buffer: &mut [u8]) -> Result<usize, FrameError> {
    let mut filled = 0;
    while filled < buffer.len() {
        match reader.read(&mut buffer[filled..]) {
            Ok(0) => break,
            Ok(n) => filled += n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(FrameError::from_io(e)),
        }
    }
    Ok(filled)
}
