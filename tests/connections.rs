//! How `rotorsweep serve` treats connections that do not behave (issue 18, finding 4), against
//! the real binary on a real port: a half-sent header, a silent connection and an idle
//! keep-alive connection are closed after their timeouts, and so is a stalled request body (but
//! a long poll is not); connections
//! over the total and per-address caps are closed at once, without holding up anyone else; with
//! thousands of idle or half-open connections `/healthz` still answers fast and the server's
//! memory stays bounded; over TLS a stalled handshake and a stalled header after the handshake
//! are closed too. And the files of finding 9: a new database, its `-wal` and `-shm`, and a
//! backup are mode 0600.
//!
//! Clients use other loopback addresses (127.0.0.2 and up, all of 127/8 is local on Linux) as
//! their source, so that the per-address cap can be told from the total one.

mod common;

use std::io::{ErrorKind, Read, Write};
use std::net::{Ipv4Addr, SocketAddr, TcpStream};
use std::os::unix::fs::PermissionsExt;
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use common::{user_add, Server, BIN};
use reqwest::Method;

/// Raises this test process's soft open-file limit to the hard one (thousands of sockets).
fn raise_open_files(needed: u64) {
    let mut lim = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit and setrlimit only read and write the struct passed.
    assert_eq!(unsafe { libc::getrlimit(libc::RLIMIT_NOFILE, &mut lim) }, 0);
    lim.rlim_cur = lim.rlim_max;
    assert_eq!(unsafe { libc::setrlimit(libc::RLIMIT_NOFILE, &lim) }, 0);
    assert!(
        lim.rlim_cur >= needed,
        "the hard open-file limit {} is below the {needed} this test needs",
        lim.rlim_cur
    );
}

/// The server's address, from its base URL.
fn address(s: &Server) -> SocketAddr {
    let hostport = s.base.split("://").nth(1).unwrap();
    hostport.parse().unwrap()
}

/// A TCP connection to `to` from the source address `from`.
fn connect_from(from: Ipv4Addr, to: SocketAddr) -> TcpStream {
    use socket2::{Domain, Protocol, SockAddr, Socket, Type};
    let socket = Socket::new(Domain::IPV4, Type::STREAM, Some(Protocol::TCP)).unwrap();
    socket
        .bind(&SockAddr::from(SocketAddr::from((from, 0))))
        .unwrap();
    socket.connect(&SockAddr::from(to)).unwrap();
    TcpStream::from(socket)
}

/// Whether the server still holds `stream` open: nothing to read yet, no end of stream.
fn is_open(stream: &TcpStream) -> bool {
    stream.set_nonblocking(true).unwrap();
    let mut b = [0u8; 1];
    let open = match stream.peek(&mut b) {
        Ok(0) => false,
        Ok(_) => true,
        Err(e) if e.kind() == ErrorKind::WouldBlock => true,
        Err(_) => false,
    };
    stream.set_nonblocking(false).unwrap();
    open
}

/// Reads (and drops) whatever comes until the server closes `stream`; the time since `since`
/// when it did, or None if it was still open `limit` after `since`.
fn closed_at(
    stream: &mut impl Read,
    set_timeout: impl Fn(Duration),
    since: Instant,
    limit: Duration,
) -> Option<Duration> {
    let mut buf = [0u8; 4096];
    loop {
        let left = limit.checked_sub(since.elapsed())?;
        set_timeout(left.max(Duration::from_millis(1)));
        match stream.read(&mut buf) {
            Ok(0) => return Some(since.elapsed()),
            Ok(_) => continue,
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                if since.elapsed() >= limit {
                    return None;
                }
            }
            Err(_) => return Some(since.elapsed()),
        }
    }
}

/// [`closed_at`] for a TCP stream.
fn tcp_closed_at(stream: &mut TcpStream, since: Instant, limit: Duration) -> Option<Duration> {
    let s = stream.try_clone().unwrap();
    closed_at(
        stream,
        |t| s.set_read_timeout(Some(t)).unwrap(),
        since,
        limit,
    )
}

/// One `GET /healthz` on a new connection from 127.0.0.1 (connect, request, whole answer):
/// its time, or None if the server closed the connection without answering 200.
fn healthz_once(to: SocketAddr) -> Option<Duration> {
    let start = Instant::now();
    let mut s = TcpStream::connect_timeout(&to, Duration::from_secs(5)).ok()?;
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    s.write_all(b"GET /healthz HTTP/1.1\r\nHost: t\r\nConnection: close\r\n\r\n")
        .ok()?;
    let mut answer = Vec::new();
    let _ = s.read_to_end(&mut answer);
    let took = start.elapsed();
    answer.starts_with(b"HTTP/1.1 200").then_some(took)
}

/// The median and the 90th percentile of `n` healthz times (panics if one is not answered).
fn healthz_latency(to: SocketAddr, n: usize) -> (Duration, Duration) {
    let mut times: Vec<Duration> = (0..n)
        .map(|i| healthz_once(to).unwrap_or_else(|| panic!("healthz {i} of {n} not answered")))
        .collect();
    times.sort();
    (times[n / 2], times[(n * 9) / 10])
}

/// The server's resident memory, bytes (/proc/PID/status VmRSS).
fn rss_bytes(s: &Server) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{}/status", s.child.id())).unwrap();
    let kb: u64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .expect("a VmRSS line");
    kb * 1024
}

/// Waits until `cond` holds (panics with `what` after 10 s).
fn eventually(what: &str, cond: impl Fn() -> bool) {
    let start = Instant::now();
    while !cond() {
        assert!(start.elapsed() < Duration::from_secs(10), "{what}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// `n` connections from `addresses` source addresses 127.0.`block`.2 and up, round robin, each
/// having sent `send` (nothing: idle).
fn open_many(to: SocketAddr, block: u8, addresses: u8, n: usize, send: &[u8]) -> Vec<TcpStream> {
    (0..n)
        .map(|i| {
            let from = Ipv4Addr::new(127, 0, block, 2 + (i % usize::from(addresses)) as u8);
            let mut c = connect_from(from, to);
            if !send.is_empty() {
                c.write_all(send).unwrap();
            }
            c
        })
        .collect()
}

const PARTIAL: &[u8] = b"GET /healthz HTTP/1.1\r\nHost: t\r\nX-Pad: ";

#[test]
fn a_half_sent_header_a_silent_connection_and_an_idle_keep_alive_close_after_the_header_timeout() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("header.db");
    let mut s = Server::start_with(&db, 0, &["--header-timeout", "1"]);
    let to = address(&s);

    let opened = Instant::now();
    let mut half = connect_from(Ipv4Addr::new(127, 0, 0, 2), to);
    half.write_all(PARTIAL).unwrap();
    half.write_all(&[b'a'; 1000]).unwrap();
    let mut silent = connect_from(Ipv4Addr::new(127, 0, 0, 2), to);
    let mut kept = connect_from(Ipv4Addr::new(127, 0, 0, 3), to);
    kept.write_all(b"GET /healthz HTTP/1.1\r\nHost: t\r\n\r\n")
        .unwrap();
    let mut answer = [0u8; 12];
    kept.read_exact(&mut answer).unwrap();
    assert_eq!(&answer, b"HTTP/1.1 200");
    std::thread::sleep(Duration::from_millis(300));
    assert!(is_open(&half) && is_open(&silent) && is_open(&kept));

    for (what, c) in [
        ("half-sent header", &mut half),
        ("silent", &mut silent),
        ("idle keep-alive", &mut kept),
    ] {
        let closed = tcp_closed_at(c, opened, Duration::from_secs(6))
            .unwrap_or_else(|| panic!("the {what} connection still open 6 s later"));
        // Timeout 1 s: closed between 0.9 and 3 s after they were opened (a noisy machine).
        assert!(
            closed >= Duration::from_millis(900) && closed <= Duration::from_secs(3),
            "the {what} connection closed {closed:?} after it opened (header timeout 1 s)"
        );
    }
    assert!(healthz_once(to).is_some(), "healthz after the timeouts");
    assert!(s.terminate(Duration::from_secs(30)).success());
}

/// The head of the answer on `stream`: its bytes up to the blank line, lower-cased.
fn answer_head(stream: &mut TcpStream) -> String {
    stream
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    let mut head = Vec::new();
    let mut b = [0u8; 1];
    while !head.ends_with(b"\r\n\r\n") {
        assert_eq!(
            stream.read(&mut b).unwrap(),
            1,
            "closed before the head ended"
        );
        head.push(b[0]);
    }
    String::from_utf8(head).unwrap().to_ascii_lowercase()
}

/// An answer given before the request's body was read (here the guard's 401, and a 400 for a
/// report past its lease's bound) says `Connection: close` and the server closes the
/// connection, so that no client sends its next request on a connection whose unread body would
/// be taken for that request; an answer to a request whose body was read keeps the connection.
#[test]
fn an_answer_before_the_body_is_read_closes_the_connection_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("unread.db");
    let token = user_add(&db, "alice", false);
    let mut s = Server::start(&db, 0);
    let to = address(&s);

    // No token: 401 before a byte of the 5,000 declared is read (100 are sent).
    let mut refused = TcpStream::connect(to).unwrap();
    refused
        .write_all(
            b"POST /api/v1/jobs HTTP/1.1\r\nHost: t\r\nContent-Type: application/json\r\n\
              Content-Length: 5000\r\n\r\n",
        )
        .unwrap();
    refused.write_all(&[b' '; 100]).unwrap();
    let head = answer_head(&mut refused);
    assert!(head.starts_with("http/1.1 401"), "{head}");
    assert!(head.contains("\r\nconnection: close\r\n"), "{head}");
    assert!(
        tcp_closed_at(&mut refused, Instant::now(), Duration::from_secs(5)).is_some(),
        "the connection of the refused request is still open"
    );

    // With the token and the whole body sent (a spec that is not valid: 400 after reading it):
    // no `Connection: close`, and the connection answers the next request.
    let body = br#"{"sweep": 1}"#;
    let mut read = TcpStream::connect(to).unwrap();
    read.write_all(
        format!(
            "POST /api/v1/jobs HTTP/1.1\r\nHost: t\r\nAuthorization: Bearer {token}\r\n\
             Content-Type: application/json\r\nContent-Length: {}\r\n\r\n",
            body.len()
        )
        .as_bytes(),
    )
    .unwrap();
    read.write_all(body).unwrap();
    let head = answer_head(&mut read);
    assert!(head.starts_with("http/1.1 400"), "{head}");
    assert!(!head.contains("connection: close"), "{head}");
    let length: usize = head
        .lines()
        .find_map(|l| l.strip_prefix("content-length: "))
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    let mut rest = vec![0u8; length];
    read.read_exact(&mut rest).unwrap();
    read.write_all(b"GET /healthz HTTP/1.1\r\nHost: t\r\n\r\n")
        .unwrap();
    let head = answer_head(&mut read);
    assert!(head.starts_with("http/1.1 200"), "{head}");
    assert!(s.terminate(Duration::from_secs(30)).success());
}

#[test]
fn an_idle_connection_closes_after_the_idle_timeout_but_a_long_poll_does_not() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("idle.db");
    let token = user_add(&db, "alice", false);
    let mut s = Server::start_with(&db, 0, &["--header-timeout", "30", "--idle-timeout", "1"]);
    let to = address(&s);

    // A connection whose request was answered, then nothing: the idle timeout (1 s) closes
    // it, long before the header timeout (30 s) would.
    let mut kept = TcpStream::connect(to).unwrap();
    kept.write_all(b"GET /healthz HTTP/1.1\r\nHost: t\r\n\r\n")
        .unwrap();
    let mut answer = [0u8; 12];
    kept.read_exact(&mut answer).unwrap();
    let answered = Instant::now();
    let closed = tcp_closed_at(&mut kept, answered, Duration::from_secs(10))
        .expect("an idle connection still open 10 s later (idle timeout 1 s)");
    assert!(
        closed >= Duration::from_millis(500) && closed <= Duration::from_secs(5),
        "{closed:?}"
    );

    // A request whose body stops half-way: its handler's read fails after the idle timeout,
    // the answer is a 400, and the connection closes; the server serves on.
    let mut stalled = TcpStream::connect(to).unwrap();
    let sent = Instant::now();
    stalled
        .write_all(
            format!(
                "POST /api/v1/jobs HTTP/1.1\r\nHost: t\r\nAuthorization: Bearer {token}\r\n\
                 Content-Type: application/json\r\nContent-Length: 100\r\n\r\n{{\"grid\""
            )
            .as_bytes(),
        )
        .unwrap();
    stalled
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    let mut answer = Vec::new();
    let _ = stalled.read_to_end(&mut answer);
    let took = sent.elapsed();
    let answer = String::from_utf8_lossy(&answer);
    assert!(answer.starts_with("HTTP/1.1 400"), "{answer}");
    assert!(answer.contains("invalid_body"), "{answer}");
    assert!(
        took >= Duration::from_millis(900) && took <= Duration::from_secs(5),
        "{took:?}"
    );
    assert!(healthz_once(to).is_some());

    // A long-polling lease request waits 3 s on an empty queue without a byte either way: a
    // request in progress is not idle, and it gets its answer.
    let start = Instant::now();
    let r = s
        .req(Method::POST, "/api/v1/leases", Some(&token))
        .json(&serde_json::json!({"worker": "w", "max_points": 1, "wait_seconds": 3}))
        .send()
        .expect("the long poll is answered, not cut off");
    assert_eq!(r.status().as_u16(), 204);
    assert!(
        start.elapsed() >= Duration::from_millis(2500),
        "{:?}",
        start.elapsed()
    );
    assert!(s.terminate(Duration::from_secs(30)).success());
}

#[test]
fn connections_over_the_caps_are_closed_at_once_and_their_slots_come_back() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("caps.db");
    raise_open_files(2_000);
    let mut s = Server::start_with(
        &db,
        0,
        &[
            "--header-timeout",
            "60",
            "--max-connections",
            "300",
            "--max-connections-per-address",
            "100",
        ],
    );
    let to = address(&s);

    // 150 from one address: 100 are held, the other 50 closed at once.
    let mut one = open_many(to, 0, 1, 150, b"");
    eventually("50 of 150 closed", || {
        one.iter().filter(|c| !is_open(c)).count() == 50
    });
    std::thread::sleep(Duration::from_millis(300));
    let closed: Vec<usize> = (0..one.len()).filter(|&i| !is_open(&one[i])).collect();
    assert_eq!(closed.len(), 50, "closed: {closed:?}");
    assert!(
        closed.iter().all(|&i| i >= 100),
        "an early connection was closed: {closed:?}"
    );
    // Closed, not merely silent: the end of the stream is there to read.
    assert!(tcp_closed_at(&mut one[149], Instant::now(), Duration::from_millis(100)).is_some());
    // Another address is not held up by the first one's.
    let (median, _) = healthz_latency(to, 10);
    assert!(
        median < Duration::from_millis(100),
        "healthz median {median:?}"
    );

    // 200 more from two other addresses fill the total of 300: a 301st, from anywhere, is
    // closed at once, not queued.
    let two = open_many(to, 1, 2, 200, b"");
    eventually("all 300 held", || two.iter().all(is_open));
    let start = Instant::now();
    assert!(
        healthz_once(to).is_none(),
        "a connection over the total cap was served"
    );
    assert!(
        start.elapsed() < Duration::from_secs(2),
        "refused after {:?}",
        start.elapsed()
    );

    // Closing the first address's connections gives their slots back.
    one.clear();
    eventually("healthz answered once slots are free", || {
        healthz_once(to).is_some()
    });
    assert!(s
        .log_text()
        .contains("connections over the cap closed at once"));
    drop(two);
    assert!(s.terminate(Duration::from_secs(30)).success());
}

#[test]
fn five_thousand_idle_or_half_open_connections_leave_healthz_fast_and_memory_bounded() {
    const N: usize = 5_000;
    const RSS_BOUND: u64 = 200 << 20;
    raise_open_files(3 * N as u64);
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("many.db");
    let token = user_add(&db, "alice", false);
    // A long header timeout, so that the connections are still held when measured.
    let mut s = Server::start_with(&db, 0, &["--header-timeout", "120"]);
    let to = address(&s);
    let rss_at_start = rss_bytes(&s);

    // From one address: the per-address cap (256 by default) holds 256, closes the rest.
    let one = open_many(to, 0, 1, N, b"");
    eventually("one address held to its cap", || {
        one.iter().filter(|c| is_open(c)).count() == 256
    });
    let (median, p90) = healthz_latency(to, 20);
    eprintln!("{N} idle from one address: 256 held, healthz median {median:?} p90 {p90:?}");
    assert!(median < Duration::from_millis(100) && p90 < Duration::from_millis(500));
    drop(one);

    // From 50 addresses, 100 each: all held (under every cap), healthz fast, memory bounded.
    for (what, send) in [("idle", &b""[..]), ("half-open (1 KB of header)", PARTIAL)] {
        let mut pad = send.to_vec();
        if !send.is_empty() {
            pad.extend(std::iter::repeat_n(b'a', 1024 - send.len()));
        }
        let many = open_many(to, 1, 50, N, &pad);
        std::thread::sleep(Duration::from_millis(500));
        let open = many.iter().filter(|c| is_open(c)).count();
        assert_eq!(open, N, "{what}: only {open} of {N} held");
        let (median, p90) = healthz_latency(to, 30);
        let rss = rss_bytes(&s);
        eprintln!(
            "{N} {what} from 50 addresses: healthz median {median:?} p90 {p90:?}, server RSS \
             {} MB (at start {} MB)",
            rss >> 20,
            rss_at_start >> 20
        );
        assert!(
            median < Duration::from_millis(100),
            "{what}: healthz median {median:?}"
        );
        assert!(
            p90 < Duration::from_millis(500),
            "{what}: healthz p90 {p90:?}"
        );
        assert!(rss < RSS_BOUND, "{what}: server RSS {} MB", rss >> 20);
        assert!(
            many.iter().all(is_open),
            "{what}: connections dropped while measured"
        );
    }

    // And it keeps serving.
    assert!(healthz_once(to).is_some());
    let (status, _) = s.get("/api/v1/jobs", &token);
    assert_eq!(status, 200);
    assert!(s.terminate(Duration::from_secs(30)).success());
}

/// A rustls client configuration that trusts `cert` alone.
fn tls_client(cert: &rcgen::Certificate) -> Arc<rustls::ClientConfig> {
    #[allow(deprecated)]
    let provider = Arc::new(rustls::crypto::ring::default_provider());
    let mut roots = rustls::RootCertStore::empty();
    roots.add(cert.der().clone()).unwrap();
    Arc::new(
        rustls::ClientConfig::builder_with_provider(provider)
            .with_safe_default_protocol_versions()
            .unwrap()
            .with_root_certificates(roots)
            .with_no_client_auth(),
    )
}

/// A TLS connection to 127.0.0.1 with its handshake done.
fn tls_connect(
    config: &Arc<rustls::ClientConfig>,
    to: SocketAddr,
) -> rustls::StreamOwned<rustls::ClientConnection, TcpStream> {
    let name = rustls::pki_types::ServerName::try_from("127.0.0.1").unwrap();
    let conn = rustls::ClientConnection::new(config.clone(), name).unwrap();
    let mut tls = rustls::StreamOwned::new(conn, TcpStream::connect(to).unwrap());
    while tls.conn.is_handshaking() {
        tls.conn.complete_io(&mut tls.sock).unwrap();
    }
    tls
}

#[test]
fn over_tls_a_stalled_handshake_and_a_stalled_header_are_closed_after_their_timeouts() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("tls.db");
    let (cert, mut flags) = tls_files(dir.path());
    flags.extend(["--tls-handshake-timeout", "1", "--header-timeout", "2"].map(String::from));
    let flags: Vec<&str> = flags.iter().map(String::as_str).collect();
    let mut s = Server::start_with(&db, 0, &flags);
    let to = address(&s);
    let config = tls_client(&cert);

    // No ClientHello at all, and half of one: both closed after the handshake timeout (1 s).
    let opened = Instant::now();
    let mut silent = TcpStream::connect(to).unwrap();
    let mut half_hello = TcpStream::connect(to).unwrap();
    half_hello
        .write_all(&[0x16, 0x03, 0x01, 0x02, 0x00, 0x01])
        .unwrap();
    for (what, c) in [
        ("no ClientHello", &mut silent),
        ("half a ClientHello", &mut half_hello),
    ] {
        let closed = tcp_closed_at(c, opened, Duration::from_secs(6))
            .unwrap_or_else(|| panic!("{what}: still open 6 s later"));
        assert!(
            closed >= Duration::from_millis(900) && closed <= Duration::from_secs(3),
            "{what}: closed {closed:?} after it opened (handshake timeout 1 s)"
        );
    }

    // A finished handshake, then half a header: closed after the header timeout (2 s), not the
    // handshake's.
    let mut tls = tls_connect(&config, to);
    let handshaken = Instant::now();
    tls.write_all(PARTIAL).unwrap();
    tls.flush().unwrap();
    let sock = tls.sock.try_clone().unwrap();
    let set_timeout = |t| sock.set_read_timeout(Some(t)).unwrap();
    let closed = closed_at(&mut tls, set_timeout, handshaken, Duration::from_secs(8))
        .expect("a stalled header over TLS still open 8 s later");
    assert!(
        closed >= Duration::from_millis(1800) && closed <= Duration::from_millis(4500),
        "the stalled TLS header closed {closed:?} after the handshake (header timeout 2 s)"
    );

    // And a whole request over TLS is answered.
    let mut tls = tls_connect(&config, to);
    tls.write_all(b"GET /healthz HTTP/1.1\r\nHost: t\r\nConnection: close\r\n\r\n")
        .unwrap();
    let mut answer = Vec::new();
    let _ = tls.read_to_end(&mut answer);
    assert!(
        answer.starts_with(b"HTTP/1.1 200"),
        "{}",
        String::from_utf8_lossy(&answer)
    );
    assert!(s.terminate(Duration::from_secs(30)).success());
}

/// A self-signed certificate for 127.0.0.1, its PEM files in `dir`, and the `serve` flags
/// that use them.
fn tls_files(dir: &Path) -> (rcgen::Certificate, Vec<String>) {
    let key = rcgen::KeyPair::generate().unwrap();
    let params = rcgen::CertificateParams::new(vec!["127.0.0.1".to_owned()]).unwrap();
    let cert = params.self_signed(&key).unwrap();
    let cert_path = dir.join("cert.pem");
    let key_path = dir.join("key.pem");
    std::fs::write(&cert_path, cert.pem()).unwrap();
    std::fs::write(&key_path, key.serialize_pem()).unwrap();
    let flags = vec![
        "--tls-cert".to_owned(),
        cert_path.to_str().unwrap().to_owned(),
        "--tls-key".to_owned(),
        key_path.to_str().unwrap().to_owned(),
    ];
    (cert, flags)
}

#[test]
fn two_thousand_stalled_tls_handshakes_leave_healthz_over_tls_fast() {
    const N: usize = 2_000;
    raise_open_files(3 * N as u64);
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("tls-many.db");
    let (cert, mut flags) = tls_files(dir.path());
    flags.extend(["--tls-handshake-timeout".to_owned(), "120".to_owned()]);
    let flags: Vec<&str> = flags.iter().map(String::as_str).collect();
    let mut s = Server::start_with(&db, 0, &flags);
    let to = address(&s);
    let config = tls_client(&cert);

    // Half a ClientHello on each, from 20 addresses (under the per-address cap).
    let stalled = open_many(to, 2, 20, N, &[0x16, 0x03, 0x01, 0x02, 0x00, 0x01]);
    std::thread::sleep(Duration::from_millis(500));
    assert_eq!(stalled.iter().filter(|c| is_open(c)).count(), N);
    let mut times: Vec<Duration> = (0..20)
        .map(|_| {
            let start = Instant::now();
            let mut tls = tls_connect(&config, to);
            tls.write_all(b"GET /healthz HTTP/1.1\r\nHost: t\r\nConnection: close\r\n\r\n")
                .unwrap();
            let mut answer = Vec::new();
            let _ = tls.read_to_end(&mut answer);
            assert!(answer.starts_with(b"HTTP/1.1 200"));
            start.elapsed()
        })
        .collect();
    times.sort();
    let (median, p90) = (times[10], times[18]);
    let rss = rss_bytes(&s);
    eprintln!(
        "{N} stalled TLS handshakes: healthz over TLS (handshake included) median {median:?} \
         p90 {p90:?}, server RSS {} MB",
        rss >> 20
    );
    assert!(
        median < Duration::from_millis(100),
        "healthz over TLS median {median:?}"
    );
    assert!(
        p90 < Duration::from_millis(500),
        "healthz over TLS p90 {p90:?}"
    );
    assert!(rss < 200 << 20, "server RSS {} MB", rss >> 20);
    assert!(
        stalled.iter().all(is_open),
        "stalled handshakes dropped early"
    );
    drop(stalled);
    assert!(s.terminate(Duration::from_secs(30)).success());
}

fn mode(path: &Path) -> u32 {
    std::fs::metadata(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .permissions()
        .mode()
        & 0o777
}

#[test]
fn a_new_database_its_wal_and_shm_and_a_backup_are_mode_0600() {
    // Under the usual umask SQLite would make them 0644; set it so that this test means
    // something whatever umask it was started with.
    // SAFETY: umask only sets the process's file mode mask.
    unsafe { libc::umask(0o022) };
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("state").join("private.db");
    user_add(&db, "alice", true);
    assert_eq!(mode(&db), 0o600, "database created by `user add`");
    let mut s = Server::start(&db, 0);
    let wal = db.with_extension("db-wal");
    let shm = db.with_extension("db-shm");
    for f in [&db, &wal, &shm] {
        assert_eq!(mode(f), 0o600, "{} while the server runs", f.display());
    }
    assert_eq!(
        mode(db.parent().unwrap()),
        0o700,
        "the directory created for it"
    );

    let backup = dir.path().join("copy.db");
    let out = std::process::Command::new(BIN)
        .args(["backup", "--db"])
        .arg(&db)
        .arg("--to")
        .arg(&backup)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(mode(&backup), 0o600, "the backup");
    let bytes = std::fs::read(&backup).unwrap();
    assert!(bytes.len() > 4096 && bytes.starts_with(b"SQLite format 3\0"));
    // The backup is a database the server opens.
    assert!(s.terminate(Duration::from_secs(30)).success());
    let mut copy = Server::start(&backup, 0);
    assert!(healthz_once(address(&copy)).is_some());
    assert!(copy.terminate(Duration::from_secs(30)).success());
}
