//! The axum server behind the page: the assets (compiled in), `/info.json`, the live
//! WebSocket `/ws` and the replay's `/replay.json`.

use std::net::SocketAddr;
use std::sync::Arc;

use axum::Router;
use axum::extract::State;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use bridge::rcg::Frame;
use tokio::sync::{broadcast, oneshot};

use crate::{MonitorError, MonitorHub, frame};

const INDEX: &str = include_str!("../assets/index.html");
const APP_JS: &str = include_str!("../assets/app.js");
const STYLE: &str = include_str!("../assets/style.css");

enum Mode {
    Live(Arc<MonitorHub>),
    Replay { frames: Arc<str>, info: Arc<str> },
}

type AppState = Arc<Mode>;

/// A running web monitor. Dropping it stops the server.
pub struct Served {
    addr: SocketAddr,
    stop: Option<oneshot::Sender<()>>,
    task: Option<tokio::task::JoinHandle<()>>,
}

impl Served {
    /// The address it listens on (the real port when asked for port 0).
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The page's URL.
    pub fn url(&self) -> String {
        format!("http://{}/", self.addr)
    }

    /// Stop serving and wait for the server task.
    pub async fn stop(mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        if let Some(t) = self.task.take() {
            let _ = t.await;
        }
    }
}

impl Drop for Served {
    fn drop(&mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
    }
}

fn asset(kind: &'static str, body: &'static str) -> Response {
    (
        [
            (header::CONTENT_TYPE, kind),
            (header::CACHE_CONTROL, "no-cache"),
        ],
        body,
    )
        .into_response()
}

async fn info(State(st): State<AppState>) -> Response {
    match &*st {
        Mode::Live(_) => (
            [(header::CONTENT_TYPE, "application/json")],
            r#"{"mode":"live"}"#,
        )
            .into_response(),
        Mode::Replay { info, .. } => (
            [(header::CONTENT_TYPE, "application/json")],
            info.to_string(),
        )
            .into_response(),
    }
}

async fn replay(State(st): State<AppState>) -> Response {
    match &*st {
        Mode::Replay { frames, .. } => (
            [(header::CONTENT_TYPE, "application/json")],
            frames.to_string(),
        )
            .into_response(),
        Mode::Live(_) => (StatusCode::NOT_FOUND, "live monitor: no replay").into_response(),
    }
}

async fn ws(State(st): State<AppState>, up: WebSocketUpgrade) -> Response {
    match &*st {
        Mode::Live(hub) => {
            let hub = Arc::clone(hub);
            up.on_upgrade(move |sock| viewer(sock, hub))
        }
        Mode::Replay { .. } => (StatusCode::NOT_FOUND, "replay: no live frames").into_response(),
    }
}

/// One viewer: the latest frame at once, then every published one. The viewer's own
/// messages are ignored; a closed or broken socket ends it.
async fn viewer(mut sock: WebSocket, hub: Arc<MonitorHub>) {
    let mut rx = hub.subscribe();
    if let Some(f) = hub.latest()
        && sock
            .send(Message::Text(f.to_string().into()))
            .await
            .is_err()
    {
        return;
    }
    loop {
        tokio::select! {
            f = rx.recv() => match f {
                Ok(f) => {
                    if sock.send(Message::Text(f.to_string().into())).await.is_err() {
                        return;
                    }
                }
                Err(broadcast::error::RecvError::Lagged(n)) => {
                    tracing::debug!(skipped = n, "slow viewer skips frames");
                }
                Err(broadcast::error::RecvError::Closed) => return,
            },
            m = sock.recv() => match m {
                Some(Ok(Message::Close(_))) | None | Some(Err(_)) => return,
                Some(Ok(_)) => {}
            },
        }
    }
}

fn router(st: AppState) -> Router {
    Router::new()
        .route(
            "/",
            get(|| async { asset("text/html; charset=utf-8", INDEX) }),
        )
        .route(
            "/app.js",
            get(|| async { asset("text/javascript; charset=utf-8", APP_JS) }),
        )
        .route(
            "/style.css",
            get(|| async { asset("text/css; charset=utf-8", STYLE) }),
        )
        .route("/info.json", get(info))
        .route("/replay.json", get(replay))
        .route("/ws", get(ws))
        .with_state(st)
}

async fn start(addr: SocketAddr, st: AppState) -> Result<Served, MonitorError> {
    let listener = tokio::net::TcpListener::bind(addr)
        .await
        .map_err(|source| MonitorError::Bind { addr, source })?;
    let addr = listener
        .local_addr()
        .map_err(|source| MonitorError::Bind { addr, source })?;
    let (stop, stopped) = oneshot::channel::<()>();
    let app = router(st);
    let task = tokio::spawn(async move {
        let res = axum::serve(listener, app)
            .with_graceful_shutdown(async {
                let _ = stopped.await;
            })
            .await;
        if let Err(e) = res {
            tracing::error!("web monitor: {e}");
        }
    });
    tracing::info!(%addr, "web monitor at http://{addr}/");
    Ok(Served {
        addr,
        stop: Some(stop),
        task: Some(task),
    })
}

/// Serve the live page for `hub` on `addr` (port 0 picks a free one). Call inside a
/// tokio runtime; it returns once listening.
pub async fn serve(addr: SocketAddr, hub: Arc<MonitorHub>) -> Result<Served, MonitorError> {
    start(addr, Arc::new(Mode::Live(hub))).await
}

/// Serve the replay page for `frames` (from [`bridge::rcg::frames`]). `errors` are the
/// log's bad lines, shown on the page.
pub async fn serve_replay(
    addr: SocketAddr,
    frames: &[Frame],
    title: &str,
    errors: &[String],
) -> Result<Served, MonitorError> {
    let mut all = String::with_capacity(frames.len() * 1200);
    all.push('[');
    for (i, f) in frames.iter().enumerate() {
        if i > 0 {
            all.push(',');
        }
        all.push_str(&frame::to_json(f));
    }
    all.push(']');
    let goals: Vec<usize> = frames
        .iter()
        .enumerate()
        .filter(|(i, f)| frame::is_goal(f) && (*i == 0 || !frame::is_goal(&frames[i - 1])))
        .map(|(i, _)| i)
        .collect();
    let info = serde_json::json!({
        "mode": "replay",
        "title": title,
        "frames": frames.len(),
        "goals": goals,
        "errors": errors,
    })
    .to_string();
    start(
        addr,
        Arc::new(Mode::Replay {
            frames: Arc::from(all),
            info: Arc::from(info),
        }),
    )
    .await
}
