//! A message as the bytes of a serialised CDR payload, and back.

use serde::{Deserialize, Serialize};

use crate::ros::error::CdrError;

/// The 4-byte encapsulation header of little-endian plain CDR.
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// `msg` as a serialised CDR payload (encapsulation header included), as it
/// travels in a DDS DATA submessage and is stored in a rosbag2 file.
pub fn to_cdr<M: Serialize>(msg: &M) -> Result<Vec<u8>, CdrError> {
    let body = ros2_client::dds::rustdds::cdr_encoding::to_vec::<M, byteorder::LittleEndian>(msg)
        .map_err(|e| CdrError(format!("CDR serialisation failed: {e}")))?;
    let mut out = Vec::with_capacity(body.len() + 4);
    out.extend_from_slice(&CDR_LE_HEADER);
    out.extend_from_slice(&body);
    Ok(out)
}

/// Reads a CDR payload (encapsulation header included; little or big endian).
pub fn from_cdr<M: for<'de> Deserialize<'de>>(bytes: &[u8]) -> Result<M, CdrError> {
    use ros2_client::dds::rustdds::cdr_encoding::from_bytes;
    if bytes.len() < 4 {
        return Err(CdrError(format!(
            "CDR payload of {} bytes has no header",
            bytes.len()
        )));
    }
    let (body, rep) = (&bytes[4..], [bytes[0], bytes[1]]);
    let r = match rep {
        [0x00, 0x01] => from_bytes::<M, byteorder::LittleEndian>(body),
        [0x00, 0x00] => from_bytes::<M, byteorder::BigEndian>(body),
        other => {
            return Err(CdrError(format!(
                "unsupported CDR representation {other:02x?}"
            )));
        }
    };
    r.map(|(m, _)| m)
        .map_err(|e| CdrError(format!("CDR deserialisation failed: {e}")))
}
