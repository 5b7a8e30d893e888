//! What the bus's integration tests share: a runtime as zenoh needs it, and a free
//! loopback endpoint for a router.

use std::net::TcpListener;

/// A multi-thread tokio runtime (zenoh refuses a current-thread one).
pub fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("tokio runtime")
}

/// A loopback TCP port nobody holds now.
pub fn free_port() -> u16 {
    let l = TcpListener::bind("127.0.0.1:0").expect("bind 127.0.0.1:0");
    l.local_addr().expect("local addr").port()
}

/// `tcp/127.0.0.1:PORT` on a free port.
pub fn free_endpoint() -> String {
    format!("tcp/127.0.0.1:{}", free_port())
}
