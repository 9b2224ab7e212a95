//! The workbench websocket (`GET /api/ws`): a client subscribes to jobs by
//! message and receives their status, metrics and live rollouts as JSON.
//!
//! Client messages: `{"subscribe": "<job id>" | "*"}` and `{"unsubscribe": …}`.

use std::collections::HashSet;
use std::sync::Arc;

use axum::extract::State;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use serde_json::json;
use tokio::sync::broadcast::error::RecvError;

use crate::jobs::Jobs;
use crate::state::{ApiError, AppState, MAX_BODY};

/// What a client may send.
#[derive(Debug, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
enum ClientMessage {
    /// Receive this job's events (`*`: every job's).
    Subscribe(String),
    /// Stop receiving them.
    Unsubscribe(String),
}

/// Most jobs one connection may subscribe to (`*` counts as one).
pub const MAX_SUBSCRIPTIONS: usize = 64;

/// A browser page may only connect from the server's own origin, and that origin must be on the
/// Host allow-list (so a page on a rebound DNS name is refused even if it names itself as Host);
/// clients that send no Origin are not browsers.
fn origin_allowed(headers: &HeaderMap, allowed: &[String]) -> bool {
    let Some(origin) = headers.get(header::ORIGIN) else { return true };
    let host = headers.get(header::HOST).and_then(|h| h.to_str().ok());
    let authority = origin.to_str().ok().and_then(|o| o.strip_prefix("http://").or_else(|| o.strip_prefix("https://")));
    matches!((authority, host), (Some(a), Some(h)) if a == h && crate::state::host_allowed(a, allowed))
}

/// Upgrades same-origin requests from allowed origins (403 otherwise), with messages capped at 1 MiB.
pub async fn upgrade(State(state): State<Arc<AppState>>, headers: HeaderMap, ws: WebSocketUpgrade) -> Response {
    if !origin_allowed(&headers, &state.allowed_hosts) {
        return ApiError(StatusCode::FORBIDDEN, "cross-origin websocket refused".into()).into_response();
    }
    let jobs = state.jobs.clone();
    ws.max_message_size(MAX_BODY).max_frame_size(MAX_BODY).on_upgrade(move |socket| client(socket, jobs))
}

async fn client(mut socket: WebSocket, jobs: Arc<Jobs>) {
    let mut events = jobs.subscribe();
    let mut topics: HashSet<String> = HashSet::new();
    loop {
        tokio::select! {
            msg = socket.recv() => {
                let Some(Ok(msg)) = msg else { return };
                let reply = match msg {
                    Message::Text(text) => match serde_json::from_str::<ClientMessage>(&text) {
                        Ok(ClientMessage::Subscribe(id)) if topics.len() >= MAX_SUBSCRIPTIONS && !topics.contains(&id) => {
                            json!({"type": "error", "message": format!("at most {MAX_SUBSCRIPTIONS} subscriptions per connection; unsubscribe first or use \"*\"")})
                        }
                        Ok(ClientMessage::Subscribe(id)) => {
                            let ack = json!({"type": "subscribed", "job": id});
                            topics.insert(id);
                            ack
                        }
                        Ok(ClientMessage::Unsubscribe(id)) => {
                            topics.remove(&id);
                            json!({"type": "unsubscribed", "job": id})
                        }
                        Err(e) => json!({"type": "error", "message": format!("bad message: {e}")}),
                    },
                    Message::Close(_) => return,
                    _ => continue,
                };
                if socket.send(Message::Text(reply.to_string().into())).await.is_err() {
                    return;
                }
            }
            ev = events.recv() => {
                let ev = match ev {
                    Ok(ev) => ev,
                    // A slow client misses events rather than stalling the jobs.
                    Err(RecvError::Lagged(_)) => continue,
                    Err(RecvError::Closed) => return,
                };
                if !(topics.contains("*") || topics.contains(ev.job())) {
                    continue;
                }
                let Ok(text) = serde_json::to_string(&ev) else { continue };
                if socket.send(Message::Text(text.into())).await.is_err() {
                    return;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn headers(origin: Option<&str>, host: &str) -> HeaderMap {
        let mut h = HeaderMap::new();
        h.insert(header::HOST, host.parse().unwrap());
        if let Some(o) = origin {
            h.insert(header::ORIGIN, o.parse().unwrap());
        }
        h
    }

    #[test]
    fn only_allowed_same_origin_pages_connect() {
        assert!(origin_allowed(&headers(None, "127.0.0.1:8080"), &[]), "not a browser");
        assert!(origin_allowed(&headers(Some("http://127.0.0.1:8080"), "127.0.0.1:8080"), &[]));
        assert!(origin_allowed(&headers(Some("http://localhost:8080"), "localhost:8080"), &[]));
        // Another page's origin, even on this host.
        assert!(!origin_allowed(&headers(Some("http://evil.example"), "127.0.0.1:8080"), &[]));
        // A rebound name that sends itself as both Origin and Host.
        assert!(!origin_allowed(&headers(Some("http://rebind.example:8080"), "rebind.example:8080"), &[]));
        let allowed = vec!["lab-box".to_string()];
        assert!(origin_allowed(&headers(Some("http://lab-box:8080"), "lab-box:8080"), &allowed));
    }
}
