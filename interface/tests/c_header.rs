//! `include/gleb_wire.h` against the Rust layout of `interface::wire`: the C header is the
//! implementers' source of truth, so every size, offset and constant must agree.

use std::mem::{offset_of, size_of};
use std::path::PathBuf;
use std::process::Command;

use interface::wire::{
    ADOPT_VERTICES, CAPABILITY_ROUTES, HEADER_SIZE, HEADER_TYPE_NAME, Header, Kind, MAX_ROUTES,
    PAYLOAD_TYPE_NAME, PROTOCOL_VERSION, Route, TEXT_CAPACITY,
};
use interface::{Field, FieldSet};

fn header_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("include/gleb_wire.h")
}

fn header_text() -> String {
    std::fs::read_to_string(header_path()).expect("include/gleb_wire.h")
}

/// Every Rust field of the header and route, with its offset.
fn rust_layout() -> Vec<(&'static str, usize)> {
    vec![
        ("sizeof(GlebHeader)", size_of::<Header>()),
        ("sizeof(GlebRoute)", size_of::<Route>()),
        ("_Alignof(GlebHeader)", std::mem::align_of::<Header>()),
        ("GlebRoute.input", offset_of!(Route, input)),
        ("GlebRoute.source", offset_of!(Route, source)),
        ("GlebRoute.extrapolate", offset_of!(Route, extrapolate)),
        ("GlebRoute.reserved", offset_of!(Route, reserved)),
        ("GlebRoute.seq", offset_of!(Route, seq)),
        ("GlebHeader.protocol", offset_of!(Header, protocol)),
        ("GlebHeader.kind", offset_of!(Header, kind)),
        ("GlebHeader.seq", offset_of!(Header, seq)),
        ("GlebHeader.t", offset_of!(Header, t)),
        ("GlebHeader.dt", offset_of!(Header, dt)),
        ("GlebHeader.inputs", offset_of!(Header, inputs)),
        ("GlebHeader.outputs", offset_of!(Header, outputs)),
        ("GlebHeader.vertices", offset_of!(Header, vertices)),
        ("GlebHeader.observables", offset_of!(Header, observables)),
        ("GlebHeader.arg", offset_of!(Header, arg)),
        ("GlebHeader.compute_ns", offset_of!(Header, compute_ns)),
        ("GlebHeader.sent_ns", offset_of!(Header, sent_ns)),
        (
            "GlebHeader.command_latency_ns",
            offset_of!(Header, command_latency_ns),
        ),
        (
            "GlebHeader.input_wait_ns",
            offset_of!(Header, input_wait_ns),
        ),
        ("GlebHeader.idle_ns", offset_of!(Header, idle_ns)),
        ("GlebHeader.source_id", offset_of!(Header, source_id)),
        ("GlebHeader.routes", offset_of!(Header, routes)),
        ("GlebHeader.route_count", offset_of!(Header, route_count)),
        ("GlebHeader.text_len", offset_of!(Header, text_len)),
        ("GlebHeader.capabilities", offset_of!(Header, capabilities)),
        ("GlebHeader.secret", offset_of!(Header, secret)),
        ("GlebHeader.text", offset_of!(Header, text)),
    ]
}

/// The C expression that gives `name`'s value.
fn c_expr(name: &str) -> String {
    match name.split_once('.') {
        Some((ty, field)) => format!("offsetof({ty}, {field})"),
        None => name.to_string(),
    }
}

#[test]
fn the_c_header_has_the_rust_layout() {
    let Some(cc) = ["cc", "gcc", "clang"]
        .into_iter()
        .find(|c| Command::new(c).arg("--version").output().is_ok())
    else {
        // The text checks below still run; this one needs a C compiler.
        println!("SKIPPED: no C compiler (cc, gcc, clang) to compile include/gleb_wire.h");
        return;
    };
    let dir = std::env::temp_dir().join(format!("gleb-c-header-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let layout = rust_layout();
    let mut program = String::from(
        "#include <stdio.h>\n#include <stddef.h>\n#include \"gleb_wire.h\"\nint main(void) {\n",
    );
    for (name, _) in &layout {
        program.push_str(&format!(
            "    printf(\"{name} %zu\\n\", (size_t)({}));\n",
            c_expr(name)
        ));
    }
    program.push_str("    return 0;\n}\n");
    let src = dir.join("layout.c");
    let exe = dir.join("layout");
    std::fs::write(&src, program).unwrap();
    let include = header_path().parent().unwrap().to_path_buf();
    let built = Command::new(cc)
        .args(["-std=c11", "-Wall", "-Werror", "-I"])
        .arg(&include)
        .arg(&src)
        .arg("-o")
        .arg(&exe)
        .output()
        .expect("run the C compiler");
    assert!(
        built.status.success(),
        "gleb_wire.h does not compile as C11: {}",
        String::from_utf8_lossy(&built.stderr)
    );
    let out = Command::new(&exe).output().expect("run the layout program");
    let text = String::from_utf8(out.stdout).unwrap();
    let c: Vec<(String, usize)> = text
        .lines()
        .map(|l| {
            let (k, v) = l.rsplit_once(' ').unwrap();
            (k.to_string(), v.parse().unwrap())
        })
        .collect();
    assert_eq!(c.len(), layout.len());
    for ((name, rust), (c_name, c_value)) in layout.iter().zip(&c) {
        assert_eq!(name, c_name);
        assert_eq!(
            *rust, *c_value,
            "{name}: {rust} in Rust, {c_value} in gleb_wire.h"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The value of `#define NAME value` in the header, as written.
fn define(text: &str, name: &str) -> String {
    text.lines()
        .find_map(|l| l.strip_prefix(&format!("#define {name} ")))
        .unwrap_or_else(|| panic!("gleb_wire.h lacks #define {name}"))
        .trim()
        .to_string()
}

/// The value of enumerator `name` (`NAME = value,`), evaluating `1u << k`.
fn enumerator(text: &str, name: &str) -> u32 {
    let rhs = text
        .lines()
        .find_map(|l| l.trim().strip_prefix(&format!("{name} = ")))
        .unwrap_or_else(|| panic!("gleb_wire.h lacks {name}"))
        .trim_end_matches(',')
        .trim();
    match rhs.split_once("<<") {
        Some((a, b)) => {
            a.trim().trim_end_matches('u').parse::<u32>().unwrap()
                << b.trim().parse::<u32>().unwrap()
        }
        None => rhs.parse().unwrap(),
    }
}

#[test]
fn the_c_header_constants_are_the_rust_constants() {
    let text = header_text();
    let unsigned = |name: &str| -> u64 {
        let v = define(&text, name);
        let v = v.trim_end_matches('u');
        match v.strip_prefix("0x") {
            Some(hex) => u64::from_str_radix(hex, 16).unwrap(),
            None => v.parse().unwrap(),
        }
    };
    assert_eq!(
        unsigned("GLEB_PROTOCOL_VERSION"),
        u64::from(PROTOCOL_VERSION)
    );
    assert_eq!(unsigned("GLEB_HEADER_SIZE"), HEADER_SIZE as u64);
    assert_eq!(unsigned("GLEB_TEXT_CAPACITY"), TEXT_CAPACITY as u64);
    assert_eq!(unsigned("GLEB_MAX_ROUTES"), MAX_ROUTES as u64);
    assert_eq!(unsigned("GLEB_ADOPT_VERTICES"), u64::from(ADOPT_VERTICES));
    assert_eq!(
        unsigned("GLEB_CAPABILITY_ROUTES"),
        u64::from(CAPABILITY_ROUTES)
    );
    assert_eq!(
        unsigned("GLEB_CAPABILITY_MARK"),
        u64::from(interface::wire::CAPABILITY_MARK)
    );
    assert_eq!(unsigned("GLEB_MARK_SLOTS"), interface::wire::MARK_SLOTS);
    assert_eq!(
        define(&text, "GLEB_HEADER_TYPE_NAME"),
        format!("\"{HEADER_TYPE_NAME}\"")
    );
    assert_eq!(
        define(&text, "GLEB_PAYLOAD_TYPE_NAME"),
        format!("\"{PAYLOAD_TYPE_NAME}\"")
    );
    let kinds = [
        ("HANDSHAKE", Kind::Handshake),
        ("INITIALIZE", Kind::Initialize),
        ("ADVANCE", Kind::Advance),
        ("SAMPLE", Kind::Sample),
        ("SAVE", Kind::Save),
        ("RESTORE", Kind::Restore),
        ("FRAME", Kind::Frame),
        ("TERMINATE", Kind::Terminate),
        ("CONNECT", Kind::Connect),
        ("MARK", Kind::Mark),
        ("ROLLBACK", Kind::Rollback),
        ("OK", Kind::Ok),
        ("DISCARD", Kind::Discard),
        ("ERROR", Kind::Error),
    ];
    for (name, kind) in kinds {
        assert_eq!(
            enumerator(&text, &format!("GLEB_KIND_{name}")),
            kind as u32,
            "{name}"
        );
    }
    let fields = [
        ("POSITION", Field::Position),
        ("VELOCITY", Field::Velocity),
        ("WINDOW_START", Field::WindowStart),
        ("WINDOW_END", Field::WindowEnd),
        ("FORCE", Field::Force),
    ];
    for (name, field) in fields {
        assert_eq!(
            enumerator(&text, &format!("GLEB_FIELD_{name}")),
            FieldSet::of(&[field]).0,
            "{name}"
        );
    }
}

#[test]
#[allow(unsafe_code)]
fn the_header_type_name_is_pinned() {
    use iceoryx2::prelude::ZeroCopySend;
    // SAFETY: type_name only returns a static string.
    let name = unsafe { <Header as ZeroCopySend>::type_name() };
    assert_eq!(name, HEADER_TYPE_NAME);
    assert!(
        HEADER_TYPE_NAME.ends_with(&format!(".v{PROTOCOL_VERSION}")),
        "the type name's suffix is the protocol version"
    );
    // SAFETY: as above.
    assert_eq!(
        unsafe { <f64 as ZeroCopySend>::type_name() },
        PAYLOAD_TYPE_NAME
    );
}
