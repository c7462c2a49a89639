//! The figure routes through the real binary: `rotorsweep serve` on 127.0.0.1:0 over a real
//! SQLite file, its own in-process workers computing the points. PNGs are decoded (png crate)
//! and their pixels counted; SVGs are parsed as XML (roxmltree) and their text read.

mod common;

use std::time::Duration;

use common::{assert_error, user_add, Server};
use reqwest::Method;
use serde_json::{json, Value};

/// GET `path`: status, content type, body bytes.
fn fetch(server: &Server, path: &str, token: &str) -> (u16, String, Vec<u8>) {
    let r = server.req(Method::GET, path, Some(token)).send().unwrap();
    let status = r.status().as_u16();
    let content_type = r
        .headers()
        .get("content-type")
        .map(|v| v.to_str().unwrap().to_owned())
        .unwrap_or_default();
    (status, content_type, r.bytes().unwrap().to_vec())
}

/// A decoded PNG: width, height, RGB(A) pixels.
fn decode_png(bytes: &[u8]) -> (u32, u32, Vec<[u8; 3]>) {
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().expect("a PNG header");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("a PNG frame");
    let channels = info.color_type.samples();
    assert!(channels >= 3, "an RGB PNG, not {:?}", info.color_type);
    let pixels = buf[..info.buffer_size()]
        .chunks(channels)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (info.width, info.height, pixels)
}

/// Pixels that are neither white, grey nor black: drawn data (the axes, labels and grid are
/// black or grey), so a count above zero means samples were drawn, not just the frame.
fn coloured(pixels: &[[u8; 3]]) -> usize {
    pixels
        .iter()
        .filter(|[r, g, b]| !(r == g && g == b))
        .count()
}

fn not_white(pixels: &[[u8; 3]]) -> usize {
    pixels.iter().filter(|p| **p != [255, 255, 255]).count()
}

/// Every `<text>` element's text, and the root element's width and height.
fn svg_texts(bytes: &[u8]) -> (Vec<String>, String, String) {
    let text = std::str::from_utf8(bytes).expect("UTF-8 SVG");
    let doc = roxmltree::Document::parse(text).expect("the SVG parses as XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    let texts = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| {
            n.descendants()
                .filter(|d| d.is_text())
                .map(|d| d.text().unwrap_or(""))
                .collect::<String>()
                .trim()
                .to_owned()
        })
        .collect();
    (
        texts,
        root.attribute("width").unwrap_or("").to_owned(),
        root.attribute("height").unwrap_or("").to_owned(),
    )
}

/// Cheap numerics: a point takes a millisecond.
fn numerics() -> Value {
    json!({"steps_per_period": 64, "discard": 5, "keep": 12})
}

#[test]
fn diagram_and_point_figures_are_images_of_the_requested_size_with_the_papers_symbols() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("figures.db");
    let token = user_add(&db, "alice", false);
    let server = Server::start(&db, 1);

    let one_axis = server.submit(
        &json!({
            "name": "diagram",
            "numerics": numerics(),
            "sweep": [{"param": "s", "start": 0.5, "stop": 2.0, "step": 0.05}]
        }),
        &token,
    );
    let two_axes = server.submit(
        &json!({
            "name": "map",
            "numerics": numerics(),
            "outputs": {"lyapunov": true},
            "sweep": [
                {"param": "s", "values": [0.5, 1.0, 1.5, 2.0]},
                {"param": "alpha", "values": [0.3, 0.6, 0.9]}
            ]
        }),
        &token,
    );
    server.wait_done(&one_axis, &token, Duration::from_secs(120));
    server.wait_done(&two_axes, &token, Duration::from_secs(120));

    // The bifurcation diagram, PNG: the requested size, samples drawn in regime colours.
    let (status, ct, png) = fetch(
        &server,
        &format!("/api/v1/jobs/{one_axis}/diagram.png?width=640&height=480"),
        &token,
    );
    assert_eq!(status, 200, "{}", String::from_utf8_lossy(&png));
    assert_eq!(ct, "image/png");
    let (w, h, pixels) = decode_png(&png);
    assert_eq!((w, h), (640, 480));
    assert!(coloured(&pixels) > 200, "{} coloured", coloured(&pixels));
    // In black, as the paper prints: no regime colour, but drawn pixels all the same.
    let (status, _, png) = fetch(
        &server,
        &format!("/api/v1/jobs/{one_axis}/diagram.png?width=500&height=400&var=x&color=black"),
        &token,
    );
    assert_eq!(status, 200);
    let (w, h, black) = decode_png(&png);
    assert_eq!((w, h), (500, 400));
    assert_eq!(coloured(&black), 0);
    assert!(not_white(&black) > 2000, "{} drawn", not_white(&black));

    // The bifurcation diagram, SVG: XML naming both panels' axes.
    let (status, ct, svg) = fetch(
        &server,
        &format!("/api/v1/jobs/{one_axis}/diagram.svg?width=800&height=600"),
        &token,
    );
    assert_eq!(status, 200);
    assert_eq!(ct, "image/svg+xml");
    let (texts, w, h) = svg_texts(&svg);
    assert_eq!((w.as_str(), h.as_str()), ("800", "600"));
    for name in ["s", "X", "Y"] {
        assert!(
            texts.iter().any(|t| t == name),
            "no axis {name:?} in {texts:?}"
        );
    }
    let (_, _, svg) = fetch(
        &server,
        &format!("/api/v1/jobs/{one_axis}/diagram.svg?var=y"),
        &token,
    );
    let (texts, ..) = svg_texts(&svg);
    assert!(texts.iter().any(|t| t == "Y") && !texts.iter().any(|t| t == "X"));

    // The regime map and LLE heat map of the two-axis job, with alpha as the paper writes it.
    let (status, _, png) = fetch(
        &server,
        &format!("/api/v1/jobs/{two_axes}/diagram.png?width=900&height=400"),
        &token,
    );
    assert_eq!(status, 200);
    let (w, h, pixels) = decode_png(&png);
    assert_eq!((w, h), (900, 400));
    assert!(coloured(&pixels) > 5000, "{} coloured", coloured(&pixels));
    let (_, _, svg) = fetch(
        &server,
        &format!("/api/v1/jobs/{two_axes}/diagram.svg"),
        &token,
    );
    let (texts, ..) = svg_texts(&svg);
    for name in ["s", "α", "LLE"] {
        assert!(texts.iter().any(|t| t == name), "no {name:?} in {texts:?}");
    }

    // A point's four panels.
    let (status, ct, png) = fetch(
        &server,
        &format!("/api/v1/jobs/{one_axis}/points/3/figure.png?width=800&height=700"),
        &token,
    );
    assert_eq!(status, 200, "{}", String::from_utf8_lossy(&png));
    assert_eq!(ct, "image/png");
    let (w, h, pixels) = decode_png(&png);
    assert_eq!((w, h), (800, 700));
    assert!(coloured(&pixels) > 500, "{} coloured", coloured(&pixels));
    let (status, _, svg) = fetch(
        &server,
        &format!("/api/v1/jobs/{one_axis}/points/3/figure.svg"),
        &token,
    );
    assert_eq!(status, 200);
    let (texts, w, h) = svg_texts(&svg);
    assert_eq!((w.as_str(), h.as_str()), ("1000", "900"));
    for name in ["X", "Y", "X'", "power (dB)"] {
        assert!(texts.iter().any(|t| t == name), "no {name:?} in {texts:?}");
    }

    // Bad sizes and options are 400s naming the parameter; unknown jobs and points 404s.
    for (query, field) in [
        ("width=4097", "width"),
        ("height=4097", "height"),
        ("width=10", "width"),
        ("height=abc", "height"),
        ("var=z", "var"),
        ("color=pink", "color"),
    ] {
        let (status, body) = server.get(
            &format!("/api/v1/jobs/{one_axis}/diagram.png?{query}"),
            &token,
        );
        assert_eq!(status, 400, "{query}: {body}");
        assert_eq!(body["error"]["field"], field, "{body}");
    }
    let (status, body) = server.get(
        &format!("/api/v1/jobs/{one_axis}/points/0/figure.svg?width=9999"),
        &token,
    );
    assert_eq!(status, 400);
    assert_error(&body, "out_of_range", Some("width"));
    assert!(body["error"]["message"].as_str().unwrap().contains("4096"));
    let (status, _) = server.get("/api/v1/jobs/999/diagram.svg", &token);
    assert_eq!(status, 404);
    let (status, _) = server.get(
        &format!("/api/v1/jobs/{one_axis}/points/31/figure.png"),
        &token,
    );
    assert_eq!(status, 404);
    let (status, _) = server.get(&format!("/api/v1/jobs/{one_axis}/diagram.png"), "wrong");
    assert_eq!(status, 401);
}

#[test]
fn figures_of_a_job_with_nothing_finished_are_conflicts() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("idle.db");
    let token = user_add(&db, "alice", false);
    // No workers: the job stays queued.
    let server = Server::start(&db, 0);
    let id = server.submit(
        &json!({"numerics": numerics(), "sweep": [{"param": "s", "values": [0.5, 1.0]}]}),
        &token,
    );
    let (status, body) = server.get(&format!("/api/v1/jobs/{id}/diagram.png"), &token);
    assert_eq!(status, 409, "{body}");
    assert_error(&body, "conflict", None);
    let (status, body) = server.get(&format!("/api/v1/jobs/{id}/points/1/figure.svg"), &token);
    assert_eq!(status, 409, "{body}");
    assert_error(&body, "conflict", None);
}

#[test]
fn a_continuation_both_diagram_draws_its_branches_in_the_pages_colours() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("branches.db");
    let token = user_add(&db, "alice", false);
    let server = Server::start(&db, 1);
    let both = server.submit(
        &json!({"numerics": numerics(),
                "sweep": [{"param": "s", "start": 0.5, "stop": 2.0, "step": 0.05, "continuation": "both"}]}),
        &token,
    );
    let plain = server.submit(
        &json!({"numerics": numerics(), "sweep": [{"param": "s", "start": 0.5, "stop": 2.0, "step": 0.05}]}),
        &token,
    );
    server.wait_done(&both, &token, Duration::from_secs(120));
    server.wait_done(&plain, &token, Duration::from_secs(120));
    let png = |path: String| {
        let (status, ct, bytes) = fetch(&server, &path, &token);
        assert_eq!((status, ct.as_str()), (200, "image/png"), "{path}");
        bytes
    };
    let of = |pixels: &[[u8; 3]], c: [u8; 3]| pixels.iter().filter(|p| **p == c).count();
    // The branch colours of the page's served palette (generated from the figures' table).
    let (status, _, js) = fetch(&server, "/assets/palette.js", &token);
    assert_eq!(status, 200);
    let js = String::from_utf8(js).unwrap();
    let colour_of = |key: &str| {
        let at = js.find(&format!("key: '{key}'")).expect(key);
        let hex = js[at..].split("colour: '#").nth(1).expect("a colour");
        let v = u32::from_str_radix(&hex[..6], 16).unwrap();
        [(v >> 16) as u8, (v >> 8) as u8, v as u8]
    };
    let (up, down) = (colour_of("up"), colour_of("down"));
    assert_ne!(up, down);
    // By default (and with color=branch) both branches in those colours; by regime, neither.
    let (_, _, branch) = decode_png(&png(format!("/api/v1/jobs/{both}/diagram.png")));
    let (_, _, named) = decode_png(&png(format!(
        "/api/v1/jobs/{both}/diagram.png?color=branch"
    )));
    let (_, _, regime) = decode_png(&png(format!(
        "/api/v1/jobs/{both}/diagram.png?color=regime"
    )));
    assert!(
        of(&branch, up) > 200 && of(&branch, down) > 200,
        "{} {}",
        of(&branch, up),
        of(&branch, down)
    );
    assert_eq!(branch, named);
    assert_eq!((of(&regime, up), of(&regime, down)), (0, 0));
    // The SVG's legend names the branches as the page's legend does.
    let (_, _, svg) = fetch(&server, &format!("/api/v1/jobs/{both}/diagram.svg"), &token);
    let (texts, _, _) = svg_texts(&svg);
    assert!(
        texts.iter().any(|t| t.starts_with("up branch")),
        "{texts:?}"
    );
    // A job without branches: color=branch is by regime.
    assert_eq!(
        png(format!("/api/v1/jobs/{plain}/diagram.png?color=branch")),
        png(format!("/api/v1/jobs/{plain}/diagram.png"))
    );
}
