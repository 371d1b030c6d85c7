//! `fieldsim protocol`: the process protocol of `exec:PATH` components: its version and
//! messages (`--schema`: their JSON Schema), and a trivial client for the overhead
//! benchmark (`--trivial-client`, hidden).

use super::Exit;
use super::args::ProtocolArgs;
use crate::external::protocol::{SCHEMA, VERSION};
use anyhow::{Context as _, Result};
use std::io::{BufRead as _, Read as _, Write as _};

/// `protocol`.
pub fn protocol(a: ProtocolArgs) -> Result<Exit> {
    if a.trivial_client {
        return trivial_client();
    }
    if a.schema {
        out!("{SCHEMA}")?;
        return Ok(Exit::Success);
    }
    out!(
        "fieldsim process protocol, version {VERSION} (docs/protocol.md)\n\
         select a client as --localizer exec:PATH or --detector exec:PATH\n\
         harness -> client: hello, then one frame per camera frame, then end\n\
         client -> harness: ready after hello, one estimate (localizer) or percepts\n  \
         (detector) per frame, or error to give up\n\
         JSON Schema of every message: fieldsim protocol --schema\n"
    )?;
    Ok(Exit::Success)
}

#[derive(serde::Deserialize)]
struct Incoming {
    #[serde(rename = "type")]
    kind: String,
    #[serde(default)]
    frame: u64,
    #[serde(default)]
    start: Option<field::Pose2>,
    #[serde(default)]
    image: Option<Image>,
}

#[derive(serde::Deserialize)]
struct Image {
    bytes: usize,
}

/// Answers `hello` with `ready` and every localizer frame with the announced start
/// pose (a detector frame with no percepts, its image bytes skipped), until `end`.
fn trivial_client() -> Result<Exit> {
    let stdin = std::io::stdin();
    let mut input = stdin.lock();
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    let mut line = String::new();
    let mut pose = field::Pose2::IDENTITY;
    loop {
        line.clear();
        if input.read_line(&mut line)? == 0 {
            return Ok(Exit::Success);
        }
        let m: Incoming = serde_json::from_str(&line).context("a message")?;
        match m.kind.as_str() {
            "hello" => {
                pose = m.start.unwrap_or(pose);
                writeln!(out, "{{\"type\":\"ready\",\"protocol\":{VERSION}}}")?;
            }
            "frame" => match m.image {
                Some(img) => {
                    std::io::copy(
                        &mut (&mut input).take(img.bytes as u64),
                        &mut std::io::sink(),
                    )?;
                    writeln!(
                        out,
                        "{{\"type\":\"percepts\",\"frame\":{},\"percepts\":[]}}",
                        m.frame
                    )?;
                }
                None => writeln!(
                    out,
                    "{{\"type\":\"estimate\",\"frame\":{},\"pose\":{}}}",
                    m.frame,
                    serde_json::to_string(&pose)?
                )?,
            },
            _ => return Ok(Exit::Success),
        }
        out.flush()?;
    }
}
