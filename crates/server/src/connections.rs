//! How `serve` accepts and serves connections: one accept loop of its own for plain HTTP and
//! TLS alike, over hyper-util's HTTP/1.1 + HTTP/2 connection builder, so that no client can hold
//! a connection, a file descriptor or the memory of a half-read request for ever.
//!
//! - **Caps.** At most [`ConnectionLimits::max_connections`] connections are open at once, and
//!   at most [`ConnectionLimits::max_connections_per_address`] from one client address (an IPv6
//!   client by its /64, the block one host or site is given), so that one address cannot take
//!   every slot. A connection over a cap is closed the moment it is accepted: the accept loop
//!   never waits for a slot, so a flood never keeps another address's connection queued.
//! - **Header timeout.** A request's header must arrive whole within
//!   [`ConnectionLimits::header_timeout`] of the server starting to wait for it (hyper's HTTP/1
//!   `header_read_timeout`; it runs while a keep-alive connection waits for its next request
//!   too, so an idle HTTP/1.1 connection is closed after it as well). A connection that has not
//!   delivered a first request in that time is closed whatever its protocol (an HTTP/2 client
//!   that sends its preface and nothing else).
//! - **Idle timeout.** A connection with no request in progress and no byte read or written
//!   for [`ConnectionLimits::idle_timeout`] is closed: an HTTP/2 connection between requests, a
//!   client that stopped reading its answer. A request in progress never counts as idle (a
//!   long-polling lease request, an on-demand computation).
//! - **Stalled request body.** A request body that delivers nothing for
//!   [`ConnectionLimits::idle_timeout`] ends in an error (the handler answers 400
//!   `invalid_body`, and the connection closes): a request whose body never comes is in
//!   progress, so the idle timeout alone would never close it.
//! - **TLS handshake timeout.** A handshake not finished within
//!   [`ConnectionLimits::tls_handshake_timeout`] is dropped.
//!
//! Shutdown keeps the order of `serve`'s module docs: when `stop` turns true the listener is
//! closed (no new connection), every open connection is told to finish (HTTP/1 closes once the
//! request in progress is answered, HTTP/2 sends GOAWAY and finishes its open streams), and
//! [`run`] returns when the last one is closed; `serve` bounds that wait by its grace period.

use std::collections::HashMap;
use std::convert::Infallible;
use std::future::Future;
use std::net::{IpAddr, SocketAddr};
use std::pin::Pin;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::task::{Context, Poll};
use std::time::{Duration, Instant};

use axum::extract::ConnectInfo;
use axum::Router;
use hyper::body::Incoming;
use hyper_util::rt::{TokioExecutor, TokioIo, TokioTimer};
use hyper_util::server::conn::auto;
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{watch, Notify};
use tower::ServiceExt;

use crate::address::address_key;

/// The default header timeout, seconds (`--header-timeout`): a browser or a worker sends a
/// header in one packet; 10 s is ample over a slow link and frees a stalled slot soon.
pub const DEFAULT_HEADER_TIMEOUT_SECONDS: u64 = 10;
/// The default idle timeout, seconds (`--idle-timeout`): longer than a dashboard's polling
/// interval, so its HTTP/2 connection is reused rather than re-opened.
pub const DEFAULT_IDLE_TIMEOUT_SECONDS: u64 = 60;
/// The default TLS handshake timeout, seconds (`--tls-handshake-timeout`).
pub const DEFAULT_TLS_HANDSHAKE_TIMEOUT_SECONDS: u64 = 10;
/// The default cap on connections from one address (`--max-connections-per-address`): a
/// browser opens six, a remote worker one or two; a lab behind one NAT address with a hundred
/// workers still fits.
pub const DEFAULT_MAX_CONNECTIONS_PER_ADDRESS: usize = 256;
/// File descriptors kept for everything that is not a client connection when the default
/// connection cap is sized from the open-file limit: the SQLite writer and readers (database,
/// `-wal`, `-shm` each), job reads, the listener, the runtimes' epoll and signal pipes, logs.
pub const FD_HEADROOM: u64 = 256;
/// The default connection cap never exceeds this, whatever the open-file limit: an idle
/// connection costs about 16 KB of server memory and one with 1 KB of a stalled header about
/// 26 KB (5,000 of each measured by tests/connections.rs: RSS 24 -> 102 and 151 MB), a header
/// at most the 32 KB read buffer more, so the cap bounds that memory at under a gigabyte.
pub const MAX_DEFAULT_CONNECTIONS: usize = 16_384;
/// The largest read buffer of an HTTP/1 connection, and so the largest request header: a
/// request's header is a few hundred bytes, and a stalled one holds no more than this.
const MAX_READ_BUFFER: usize = 32 * 1024;

/// The connection limits of `serve` (module docs).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ConnectionLimits {
    /// How long a request's header may take to arrive (`--header-timeout`).
    pub header_timeout: Duration,
    /// How long a connection may sit with no request and no traffic (`--idle-timeout`).
    pub idle_timeout: Duration,
    /// How long a TLS handshake may take (`--tls-handshake-timeout`).
    pub tls_handshake_timeout: Duration,
    /// The most connections open at once (`--max-connections`); None: sized from the
    /// open-file limit at start-up ([`default_max_connections`]).
    pub max_connections: Option<usize>,
    /// The most connections open at once from one address (`--max-connections-per-address`).
    pub max_connections_per_address: usize,
}

impl Default for ConnectionLimits {
    /// 10 s for a header and a TLS handshake, 60 s idle, 256 connections per address, the
    /// total sized from the open-file limit.
    fn default() -> Self {
        ConnectionLimits {
            header_timeout: Duration::from_secs(DEFAULT_HEADER_TIMEOUT_SECONDS),
            idle_timeout: Duration::from_secs(DEFAULT_IDLE_TIMEOUT_SECONDS),
            tls_handshake_timeout: Duration::from_secs(DEFAULT_TLS_HANDSHAKE_TIMEOUT_SECONDS),
            max_connections: None,
            max_connections_per_address: DEFAULT_MAX_CONNECTIONS_PER_ADDRESS,
        }
    }
}

/// Raises the soft limit of open files (RLIMIT_NOFILE) to the hard limit and returns the
/// limit now in force (None where there is no such limit or it cannot be read). Every
/// connection is a file descriptor: at the usual soft limit of 1,024 a thousand idle sockets
/// would leave no descriptor for the database or for `/healthz`.
pub fn raise_open_file_limit() -> Option<u64> {
    #[cfg(unix)]
    {
        let mut lim = libc::rlimit {
            rlim_cur: 0,
            rlim_max: 0,
        };
        // SAFETY: getrlimit and setrlimit only read and write the struct passed.
        if unsafe { libc::getrlimit(libc::RLIMIT_NOFILE, &mut lim) } != 0 {
            return None;
        }
        if lim.rlim_cur < lim.rlim_max {
            let raised = libc::rlimit {
                rlim_cur: lim.rlim_max,
                rlim_max: lim.rlim_max,
            };
            // SAFETY: as above.
            if unsafe { libc::setrlimit(libc::RLIMIT_NOFILE, &raised) } == 0 {
                lim.rlim_cur = lim.rlim_max;
            }
        }
        // rlim_t is u64 on Linux, not on every unix.
        #[allow(clippy::useless_conversion)]
        let soft = u64::try_from(lim.rlim_cur).unwrap_or(u64::MAX);
        Some(soft)
    }
    #[cfg(not(unix))]
    {
        None
    }
}

/// The connection cap when `--max-connections` is not given: the open-file limit less
/// [`FD_HEADROOM`] (at least 64), at most [`MAX_DEFAULT_CONNECTIONS`].
pub fn default_max_connections(open_file_limit: Option<u64>) -> usize {
    match open_file_limit {
        Some(n) => usize::try_from(n.saturating_sub(FD_HEADROOM).max(64))
            .unwrap_or(usize::MAX)
            .min(MAX_DEFAULT_CONNECTIONS),
        None => MAX_DEFAULT_CONNECTIONS,
    }
}

/// The open connections, in all and by address.
#[derive(Debug)]
struct Slots {
    max: usize,
    per_address: usize,
    open: Mutex<(usize, HashMap<IpAddr, usize>)>,
    /// Signalled when the last connection closes (shutdown waits on it).
    drained: Notify,
}

/// Why a connection was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Refused {
    Total,
    Address,
}

impl Slots {
    fn new(max: usize, per_address: usize) -> Arc<Slots> {
        Arc::new(Slots {
            max,
            per_address,
            open: Mutex::new((0, HashMap::new())),
            drained: Notify::new(),
        })
    }

    /// A slot for a connection from `ip`, or why not.
    fn take(self: &Arc<Self>, ip: IpAddr) -> Result<Slot, Refused> {
        let key = address_key(ip);
        let mut open = self.open.lock().unwrap_or_else(|e| e.into_inner());
        if open.0 >= self.max {
            return Err(Refused::Total);
        }
        let here = open.1.entry(key).or_insert(0);
        if *here >= self.per_address {
            return Err(Refused::Address);
        }
        *here += 1;
        open.0 += 1;
        Ok(Slot {
            slots: self.clone(),
            key,
        })
    }

    fn count(&self) -> usize {
        self.open.lock().unwrap_or_else(|e| e.into_inner()).0
    }
}

/// One open connection's place in [`Slots`], given back when dropped.
struct Slot {
    slots: Arc<Slots>,
    key: IpAddr,
}

impl Drop for Slot {
    fn drop(&mut self) {
        let mut open = self.slots.open.lock().unwrap_or_else(|e| e.into_inner());
        open.0 -= 1;
        if let Some(n) = open.1.get_mut(&self.key) {
            *n -= 1;
            if *n == 0 {
                open.1.remove(&self.key);
            }
        }
        if open.0 == 0 {
            self.slots.drained.notify_waiters();
        }
    }
}

/// Milliseconds since the first call: a clock an atomic can hold.
fn now_ms() -> u64 {
    static START: OnceLock<Instant> = OnceLock::new();
    let start = *START.get_or_init(Instant::now);
    u64::try_from(start.elapsed().as_millis()).unwrap_or(u64::MAX)
}

/// What a connection's watchdog needs to know: the last traffic, the requests in progress
/// and whether one ever arrived.
#[derive(Debug, Default)]
struct Activity {
    last_ms: AtomicU64,
    in_flight: AtomicUsize,
    requests: AtomicU64,
}

impl Activity {
    fn touch(&self) {
        self.last_ms.store(now_ms(), Ordering::Relaxed);
    }
}

/// A request in progress on a connection; its end is activity.
struct InFlight(Arc<Activity>);

impl InFlight {
    fn begin(activity: &Arc<Activity>) -> InFlight {
        activity.in_flight.fetch_add(1, Ordering::AcqRel);
        activity.requests.fetch_add(1, Ordering::AcqRel);
        InFlight(activity.clone())
    }
}

impl Drop for InFlight {
    fn drop(&mut self) {
        self.0.touch();
        self.0.in_flight.fetch_sub(1, Ordering::AcqRel);
    }
}

/// A TCP stream that records each read and write that moved bytes.
struct Watched {
    inner: TcpStream,
    activity: Arc<Activity>,
}

impl AsyncRead for Watched {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<std::io::Result<()>> {
        let before = buf.filled().len();
        let r = Pin::new(&mut self.inner).poll_read(cx, buf);
        if buf.filled().len() > before {
            self.activity.touch();
        }
        r
    }
}

impl AsyncWrite for Watched {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<std::io::Result<usize>> {
        let r = Pin::new(&mut self.inner).poll_write(cx, buf);
        if matches!(r, Poll::Ready(Ok(n)) if n > 0) {
            self.activity.touch();
        }
        r
    }

    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[std::io::IoSlice<'_>],
    ) -> Poll<std::io::Result<usize>> {
        let r = Pin::new(&mut self.inner).poll_write_vectored(cx, bufs);
        if matches!(r, Poll::Ready(Ok(n)) if n > 0) {
            self.activity.touch();
        }
        r
    }

    fn is_write_vectored(&self) -> bool {
        self.inner.is_write_vectored()
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        Pin::new(&mut self.inner).poll_flush(cx)
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        Pin::new(&mut self.inner).poll_shutdown(cx)
    }
}

/// A request body that fails once no frame has come for `timeout` (module docs).
struct TimedBody {
    inner: Incoming,
    timeout: Duration,
    deadline: Pin<Box<tokio::time::Sleep>>,
}

impl TimedBody {
    fn new(inner: Incoming, timeout: Duration) -> TimedBody {
        TimedBody {
            inner,
            timeout,
            deadline: Box::pin(tokio::time::sleep(timeout)),
        }
    }
}

/// The error of a [`TimedBody`] that stalled.
#[derive(Debug, thiserror::Error)]
#[error("no byte of the request body for {0:?}")]
struct BodyStalled(Duration);

impl http_body::Body for TimedBody {
    type Data = axum::body::Bytes;
    type Error = Box<dyn std::error::Error + Send + Sync>;

    fn poll_frame(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<http_body::Frame<Self::Data>, Self::Error>>> {
        let this = &mut *self;
        match Pin::new(&mut this.inner).poll_frame(cx) {
            Poll::Ready(frame) => {
                let next = tokio::time::Instant::now() + this.timeout;
                this.deadline.as_mut().reset(next);
                Poll::Ready(frame.map(|f| f.map_err(Into::into)))
            }
            Poll::Pending => match this.deadline.as_mut().poll(cx) {
                Poll::Ready(()) => Poll::Ready(Some(Err(BodyStalled(this.timeout).into()))),
                Poll::Pending => Poll::Pending,
            },
        }
    }

    fn is_end_stream(&self) -> bool {
        self.inner.is_end_stream()
    }

    fn size_hint(&self) -> http_body::SizeHint {
        self.inner.size_hint()
    }
}

/// Resolves when the connection should be closed for want of a request or of traffic
/// (module docs); never while a request is in progress.
async fn watchdog(activity: &Activity, header_timeout: Duration, idle_timeout: Duration) {
    let ms = |d: Duration| u64::try_from(d.as_millis()).unwrap_or(u64::MAX);
    let (header_ms, idle_ms) = (ms(header_timeout), ms(idle_timeout));
    let first_request_due = now_ms().saturating_add(header_ms);
    loop {
        let now = now_ms();
        let until = if activity.in_flight.load(Ordering::Acquire) > 0 {
            now.saturating_add(idle_ms)
        } else {
            let idle_due = activity
                .last_ms
                .load(Ordering::Relaxed)
                .saturating_add(idle_ms);
            if activity.requests.load(Ordering::Acquire) == 0 {
                // No request yet: the header timeout, and a look again when the idle
                // timeout would fall due, in case the first one comes and goes by then.
                if first_request_due <= now {
                    return;
                }
                first_request_due.min(idle_due.max(now + 1))
            } else if idle_due <= now {
                return;
            } else {
                idle_due
            }
        };
        tokio::time::sleep(Duration::from_millis(until - now)).await;
    }
}

/// What every connection task shares.
struct Shared {
    router: Router,
    builder: auto::Builder<TokioExecutor>,
    tls: Option<tokio_rustls::TlsAcceptor>,
    limits: ConnectionLimits,
}

/// Serves `router` on `listener` (TLS with `tls`) under `limits` until `stop` turns true and
/// every open connection has finished (module docs). `max_connections` is the cap in force
/// (`limits.max_connections` or the default sized at start-up).
pub(crate) async fn run(
    listener: TcpListener,
    router: Router,
    tls: Option<Arc<rustls::ServerConfig>>,
    limits: ConnectionLimits,
    max_connections: usize,
    mut stop: watch::Receiver<bool>,
) {
    let mut builder = auto::Builder::new(TokioExecutor::new());
    builder
        .http1()
        .timer(TokioTimer::new())
        .header_read_timeout(limits.header_timeout)
        .max_buf_size(MAX_READ_BUFFER)
        .keep_alive(true);
    builder.http2().timer(TokioTimer::new());
    let slots = Slots::new(
        max_connections.max(1),
        limits.max_connections_per_address.max(1),
    );
    let shared = Arc::new(Shared {
        router,
        builder,
        tls: tls.map(tokio_rustls::TlsAcceptor::from),
        limits,
    });

    // Refusals are counted and logged at most every 10 s: a flood must not flood the log.
    let mut refused: u64 = 0;
    let mut last_report: Option<Instant> = None;
    loop {
        let accepted = tokio::select! {
            accepted = listener.accept() => accepted,
            _ = stop.wait_for(|stop| *stop) => break,
        };
        let (stream, peer) = match accepted {
            Ok(accepted) => accepted,
            Err(e) => {
                // Out of descriptors (EMFILE) or memory: the pending connection stays in the
                // backlog; pause briefly rather than spin on the error.
                tracing::warn!(error = %e, "accepting a connection failed");
                tokio::time::sleep(Duration::from_millis(50)).await;
                continue;
            }
        };
        match slots.take(peer.ip()) {
            Ok(slot) => {
                let _ = stream.set_nodelay(true);
                tokio::spawn(serve_connection(
                    stream,
                    peer,
                    slot,
                    shared.clone(),
                    stop.clone(),
                ));
            }
            Err(why) => {
                drop(stream);
                refused += 1;
                if last_report.is_none_or(|t| t.elapsed() >= Duration::from_secs(10)) {
                    tracing::warn!(
                        refused,
                        cap = match why {
                            Refused::Total => "max-connections",
                            Refused::Address => "max-connections-per-address",
                        },
                        %peer,
                        "connections over the cap closed at once"
                    );
                    last_report = Some(Instant::now());
                    refused = 0;
                }
            }
        }
    }
    drop(listener);
    loop {
        let drained = slots.drained.notified();
        if slots.count() == 0 {
            return;
        }
        drained.await;
    }
}

/// One connection: the TLS handshake if any, then HTTP until the client closes, a timeout
/// fires or shutdown has finished it.
async fn serve_connection(
    stream: TcpStream,
    peer: SocketAddr,
    _slot: Slot,
    shared: Arc<Shared>,
    mut stop: watch::Receiver<bool>,
) {
    let activity = Arc::new(Activity::default());
    activity.touch();
    let io = Watched {
        inner: stream,
        activity: activity.clone(),
    };
    match &shared.tls {
        None => drive(io, peer, &shared, activity, stop).await,
        Some(acceptor) => {
            let handshake =
                tokio::time::timeout(shared.limits.tls_handshake_timeout, acceptor.accept(io));
            let tls = tokio::select! {
                tls = handshake => tls,
                _ = stop.wait_for(|stop| *stop) => return,
            };
            match tls {
                Ok(Ok(tls)) => drive(tls, peer, &shared, activity, stop).await,
                Ok(Err(e)) => tracing::debug!(%peer, error = %e, "TLS handshake failed"),
                Err(_) => tracing::debug!(%peer, "TLS handshake timed out"),
            }
        }
    }
}

/// HTTP/1.1 or HTTP/2 on `io` (module docs).
async fn drive<I>(
    io: I,
    peer: SocketAddr,
    shared: &Shared,
    activity: Arc<Activity>,
    mut stop: watch::Receiver<bool>,
) where
    I: AsyncRead + AsyncWrite + Unpin + Send + 'static,
{
    let router = shared.router.clone();
    let requests = activity.clone();
    let body_timeout = shared.limits.idle_timeout;
    let service = hyper::service::service_fn(move |req: hyper::Request<Incoming>| {
        let mut req = req.map(|body| axum::body::Body::new(TimedBody::new(body, body_timeout)));
        // Handlers that want the client's address take `ConnectInfo<SocketAddr>`, as under
        // axum::serve's `into_make_service_with_connect_info`.
        req.extensions_mut().insert(ConnectInfo(peer));
        let in_flight = InFlight::begin(&requests);
        let router = router.clone();
        async move {
            let answer: Result<_, Infallible> = router.oneshot(req).await;
            drop(in_flight);
            answer
        }
    });
    let conn = shared.builder.serve_connection(TokioIo::new(io), service);
    tokio::pin!(conn);
    let limits = &shared.limits;
    let idle = watchdog(&activity, limits.header_timeout, limits.idle_timeout);
    tokio::pin!(idle);
    tokio::select! {
        served = conn.as_mut() => {
            if let Err(e) = served {
                tracing::debug!(%peer, error = %e, "connection closed with an error");
            }
            return;
        }
        _ = &mut idle => {
            tracing::debug!(%peer, "connection closed: no request or no traffic in time");
            return;
        }
        _ = stop.wait_for(|stop| *stop) => {}
    }
    // Shutdown: the request in progress is answered, then the connection closes.
    conn.as_mut().graceful_shutdown();
    tokio::select! {
        _ = conn.as_mut() => {}
        _ = &mut idle => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_cap_leaves_headroom_and_has_a_ceiling() {
        assert_eq!(default_max_connections(Some(1024)), 768);
        assert_eq!(default_max_connections(Some(100)), 64);
        assert_eq!(default_max_connections(Some(20_000)), 16_384);
        assert_eq!(default_max_connections(None), 16_384);
    }

    #[test]
    fn slots_cap_each_address_and_the_total_and_come_back_when_dropped() {
        let slots = Slots::new(3, 2);
        let one: IpAddr = "127.0.0.2".parse().unwrap();
        let two: IpAddr = "127.0.0.3".parse().unwrap();
        let a = slots.take(one).unwrap();
        let _b = slots.take(one).unwrap();
        assert_eq!(slots.take(one).err(), Some(Refused::Address));
        let _c = slots.take(two).unwrap();
        assert_eq!(slots.take(two).err(), Some(Refused::Total));
        drop(a);
        assert_eq!(slots.count(), 2);
        assert!(slots.take(one).is_ok());
    }
}
