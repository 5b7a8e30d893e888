pub mod decode;
pub mod bus;
pub mod coach;
pub mod agreement;
pub mod server;
pub mod trace_check;
pub mod replay;
