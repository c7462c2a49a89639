//! The account and database commands through the real binary: `rotorsweep user
//! add|list|disable|enable`, `rotorsweep token create|list|revoke`, `rotorsweep audit`,
//! `rotorsweep backup` (tests/cli.rs style: exit codes, stdout, no partial files).

use std::path::Path;
use std::process::{Command, Output};

fn rotorsweep(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rotorsweep"))
        .args(args)
        .env("USER", "tester")
        .output()
        .expect("the binary runs")
}

fn ok(args: &[&str]) -> String {
    let o = rotorsweep(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

fn fails(args: &[&str], code: i32) -> String {
    let o = rotorsweep(args);
    assert_eq!(o.status.code(), Some(code), "{args:?}");
    String::from_utf8(o.stderr).unwrap()
}

fn db_arg(p: &Path) -> String {
    p.to_str().unwrap().to_owned()
}

#[test]
fn users_are_added_listed_disabled_and_enabled() {
    let dir = tempfile::tempdir().unwrap();
    let db = db_arg(&dir.path().join("lab.db"));
    let out = ok(&["user", "add", "alice", "--db", &db]);
    let token = out.lines().last().unwrap();
    assert!(token.starts_with("rs_") && token.len() == 67, "{out}");
    ok(&["user", "add", "root", "--admin", "--db", &db]);
    assert!(fails(&["user", "add", "alice", "--db", &db], 2).contains("already exists"));
    assert!(fails(&["user", "add", "a b", "--db", &db], 2).contains("name"));

    let list = ok(&["user", "list", "--db", &db]);
    let alice = list.lines().find(|l| l.contains("alice")).unwrap();
    assert!(
        alice.contains("member") && alice.trim_end().ends_with('-'),
        "{list}"
    );
    assert!(
        list.lines()
            .any(|l| l.contains("root") && l.contains("admin")),
        "{list}"
    );

    ok(&["user", "disable", "alice", "--db", &db]);
    let list = ok(&["user", "list", "--db", &db]);
    let alice = list.lines().find(|l| l.contains("alice")).unwrap();
    assert!(alice.trim_end().ends_with('Z'), "a disabling time: {list}");
    ok(&["user", "enable", "alice", "--db", &db]);
    let list = ok(&["user", "list", "--db", &db]);
    assert!(list
        .lines()
        .find(|l| l.contains("alice"))
        .unwrap()
        .trim_end()
        .ends_with('-'));
    assert!(fails(&["user", "disable", "nobody", "--db", &db], 2).contains("no user"));
    // Listing a database that does not exist does not create one.
    let missing = dir.path().join("missing.db");
    fails(&["user", "list", "--db", &db_arg(&missing)], 2);
    assert!(!missing.exists());
}

#[test]
fn tokens_are_created_listed_and_revoked_and_the_audit_log_shows_it() {
    let dir = tempfile::tempdir().unwrap();
    let db = db_arg(&dir.path().join("lab.db"));
    ok(&["user", "add", "alice", "--db", &db]);
    let out = ok(&[
        "token",
        "create",
        "--user",
        "alice",
        "--name",
        "slurm",
        "--worker",
        "--expires-in",
        "30d",
        "--db",
        &db,
    ]);
    let (first, token) = (out.lines().next().unwrap(), out.lines().last().unwrap());
    assert!(token.starts_with("rs_"), "{out}");
    assert!(
        first.contains("role worker") && first.contains("expires"),
        "{out}"
    );
    let id = first.split_whitespace().nth(2).unwrap();
    assert!(fails(
        &["token", "create", "--user", "alice", "--name", "slurm", "--db", &db],
        2
    )
    .contains("already exists"));
    fails(&["token", "create", "--user", "nobody", "--db", &db], 2);
    fails(
        &[
            "token",
            "create",
            "--user",
            "alice",
            "--expires-in",
            "5x",
            "--db",
            &db,
        ],
        2,
    );

    let list = ok(&["token", "list", "--user", "alice", "--db", &db]);
    let row = list.lines().find(|l| l.contains("slurm")).unwrap();
    assert!(row.contains("worker") && row.contains("active"), "{list}");
    assert!(list.lines().any(|l| l.contains("default")), "{list}");
    // Only the hash is stored: the token text appears in no listing.
    assert!(!list.contains(token));

    ok(&["token", "revoke", id, "--db", &db]);
    let list = ok(&["token", "list", "--db", &db]);
    assert!(list
        .lines()
        .find(|l| l.contains("slurm"))
        .unwrap()
        .contains("revoked"));
    fails(&["token", "revoke", "999", "--db", &db], 2);

    let audit = ok(&["audit", "--db", &db]);
    let lines: Vec<&str> = audit.lines().collect();
    // Newest first: revoke, create, user add; by the operating-system user.
    assert_eq!(lines.len(), 3, "{audit}");
    assert!(lines[0].contains("token_revoke") && lines[0].contains(&format!("token {id}")));
    assert!(lines[1].contains("token_create") && lines[1].contains("worker"));
    assert!(lines[2].contains("user_add") && lines[2].contains("user alice"));
    assert!(lines.iter().all(|l| l.contains("cli:tester")), "{audit}");
    let only = ok(&["audit", "--action", "token_create", "--db", &db]);
    assert_eq!(only.lines().count(), 1, "{only}");
    fails(&["audit", "--action", "nonsense", "--db", &db], 2);
}

#[test]
fn backup_writes_a_new_file_and_never_overwrites() {
    let dir = tempfile::tempdir().unwrap();
    let db = db_arg(&dir.path().join("lab.db"));
    ok(&["user", "add", "alice", "--db", &db]);
    let to = dir.path().join("copy.db");
    ok(&["backup", "--db", &db, "--to", &db_arg(&to)]);
    // The copy is a database of its own, with the user in it.
    let list = ok(&["user", "list", "--db", &db_arg(&to)]);
    assert!(list.contains("alice"), "{list}");
    let before = std::fs::read(&to).unwrap();
    assert!(fails(&["backup", "--db", &db, "--to", &db_arg(&to)], 2).contains("exists"));
    assert_eq!(
        std::fs::read(&to).unwrap(),
        before,
        "the existing file is untouched"
    );
    let missing = dir.path().join("none.db");
    fails(
        &[
            "backup",
            "--db",
            &db_arg(&missing),
            "--to",
            &db_arg(&dir.path().join("x.db")),
        ],
        2,
    );
    assert!(!dir.path().join("x.db").exists() && !missing.exists());
}
