//! Reads an ergsim run log with the Rust `mcap` crate (an independent MCAP reader) and prints
//! every message (topic, schema, encodings, times, size, FNV-1a hash of its bytes), the summary's
//! statistics, and every metadata record and attachment found through the summary's indexes.
//! tests/log/test_rust_reader.py compares this with what the Python readers find.

use std::collections::BTreeMap;

fn fnv1a(data: &[u8]) -> u64 {
    let mut hash: u64 = 0xcbf29ce484222325;
    for byte in data {
        hash ^= u64::from(*byte);
        hash = hash.wrapping_mul(0x100000001b3);
    }
    hash
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).ok_or("usage: ergsim-log-check LOG.mcap")?;
    let buf = std::fs::read(&path)?;
    let mut counts: BTreeMap<String, u64> = BTreeMap::new();
    for message in mcap::MessageStream::new(&buf)? {
        let message = message?;
        let channel = &message.channel;
        let schema = channel.schema.as_ref().ok_or("a channel without a schema")?;
        println!(
            "message\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{:016x}",
            channel.topic,
            schema.name,
            schema.encoding,
            channel.message_encoding,
            message.log_time,
            message.publish_time,
            message.data.len(),
            fnv1a(&message.data)
        );
        *counts.entry(channel.topic.clone()).or_default() += 1;
    }
    let summary = mcap::Summary::read(&buf)?.ok_or("no summary section")?;
    let stats = summary.stats.as_ref().ok_or("no statistics record")?;
    println!(
        "statistics\t{}\t{}\t{}\t{}\t{}\t{}",
        stats.message_count,
        stats.schema_count,
        stats.channel_count,
        stats.attachment_count,
        stats.metadata_count,
        stats.chunk_count
    );
    for index in &summary.metadata_indexes {
        let record = mcap::read::metadata(&buf, index)?;
        println!("metadata\t{}\t{}", record.name, record.metadata.len());
    }
    for index in &summary.attachment_indexes {
        let attachment = mcap::read::attachment(&buf, index)?;
        println!(
            "attachment\t{}\t{}\t{}\t{:016x}",
            attachment.name,
            attachment.media_type,
            attachment.data.len(),
            fnv1a(&attachment.data)
        );
    }
    for (topic, n) in counts {
        println!("count\t{topic}\t{n}");
    }
    Ok(())
}
