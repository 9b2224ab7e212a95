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

use crate::http::{ApiError, AppState, MAX_BODY};
use crate::jobs::Jobs;

/// What a client may send.
#[derive(Debug, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
enum ClientMessage {
    /// Receive this job's events (`*`: every job's).
    Subscribe(String),
    /// Stop receiving them.
    Unsubscribe(String),
}

/// A browser page may only connect from the server's own origin; clients that send no Origin are not browsers.
fn same_origin(headers: &HeaderMap) -> bool {
    let Some(origin) = headers.get(header::ORIGIN) else { return true };
    let host = headers.get(header::HOST).and_then(|h| h.to_str().ok());
    let authority = origin.to_str().ok().and_then(|o| o.strip_prefix("http://").or_else(|| o.strip_prefix("https://")));
    matches!((authority, host), (Some(a), Some(h)) if a == h)
}

/// Upgrades same-origin requests (403 otherwise), with messages capped at 1 MiB.
pub async fn upgrade(State(state): State<Arc<AppState>>, headers: HeaderMap, ws: WebSocketUpgrade) -> Response {
    if !same_origin(&headers) {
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
