//! The MQTT side: the event loop's poller and what it passes on.

use rumqttc::{Event, EventLoop, Packet};
use std::time::{Duration, Instant};
use tokio::sync::mpsc;

/// What the MQTT poller passes on.
pub(super) enum Net {
    Up,
    Down(String),
    Msg(String, bytes::Bytes, Instant),
}

/// A short id unique to this start (milliseconds since 1970, base 36).
pub(super) fn boot_id() -> String {
    let ms = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as u64);
    let mut n = ms;
    let mut s = Vec::new();
    while n > 0 {
        s.push(b"0123456789abcdefghijklmnopqrstuvwxyz"[(n % 36) as usize]);
        n /= 36;
    }
    s.reverse();
    String::from_utf8(s).unwrap_or_default()
}

/// Polls the MQTT event loop for ever (it reconnects by itself on the next poll after an
/// error), passing on what matters, with back-off after errors.
pub(super) async fn poll(mut el: EventLoop, tx: mpsc::Sender<Net>) {
    let mut backoff = Duration::from_millis(200);
    loop {
        let net = match el.poll().await {
            Ok(Event::Incoming(Packet::ConnAck(_))) => {
                backoff = Duration::from_millis(200);
                Net::Up
            }
            Ok(Event::Incoming(Packet::Publish(p))) => Net::Msg(p.topic, p.payload, Instant::now()),
            Ok(_) => continue,
            Err(e) => {
                let _ = tx.send(Net::Down(e.to_string())).await;
                tokio::time::sleep(backoff).await;
                backoff = (backoff * 2).min(Duration::from_secs(5));
                continue;
            }
        };
        if tx.send(net).await.is_err() {
            return;
        }
    }
}
