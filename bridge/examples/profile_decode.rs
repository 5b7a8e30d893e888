//! A tight decode loop for profilers (`perf record`, `valgrind --tool=callgrind`):
//! `cargo run --release -p lockerroom-bridge --example profile_decode -- see|sense N`.

const SENSE_BODY: &[u8] = b"(sense_body 120 (view_mode high normal) (stamina 7990 1 130510) (speed 0.42 -12) (head_angle 10) (kick 3) (dash 41) (turn 12) (say 2) (turn_neck 3) (catch 0) (move 1) (change_view 3) (change_focus 1) (arm (movable 0) (expires 0) (target 0 0) (count 1)) (focus (target l 3) (count 1)) (tackle (expires 0) (count 0)) (collision none) (foul (charged 0) (card none)) (focus_point 10 20))";

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args
        .get(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    let msg: Vec<u8> = match args.get(1).map(String::as_str) {
        Some("see") => std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../shared/fixtures/rcssserver/teams.alpha2.txt"
        ))
        .ok()
        .and_then(|t| {
            t.lines()
                .filter(|l| l.contains("(see "))
                .max_by_key(|l| l.len())
                .map(|l| l.splitn(4, ' ').nth(3).unwrap_or("").as_bytes().to_vec())
        })
        .unwrap_or_default(),
        _ => SENSE_BODY.to_vec(),
    };
    let start = std::time::Instant::now();
    let mut total = 0usize;
    for _ in 0..n {
        if let Ok(d) = bridge::ServerMessage::decode(std::hint::black_box(&msg)) {
            total += std::mem::size_of_val(&d.message);
        }
    }
    let per = start.elapsed().as_nanos() as f64 / n as f64;
    println!("{} bytes, {per:.0} ns per decode ({total})", msg.len());
}
