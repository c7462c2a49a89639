//! What the router tests share (a module of each test target, not a target of its own).

/// Serves `app` on 127.0.0.1 at a port the system picks, for the rest of the test's runtime, and
/// gives its base URL (`http://127.0.0.1:PORT`).
pub async fn serve(app: axum::Router) -> String {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    tokio::spawn(async move { axum::serve(listener, app).await.unwrap() });
    format!("http://{addr}")
}
