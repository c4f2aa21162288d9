//! Tests of the field walker: every bad field reported at its path, numbers beyond `f64` named.

use super::*;
use serde_json::json;

#[test]
fn fields_report_missing_wrong_type_and_range() {
    let v = json!({ "a": "x", "n": -1, "c": 2.5, "z": null, "e": "" });
    let mut sink = Sink::default();
    let o = Obj::new(&v, "items[0]".into(), "an item", &mut sink).unwrap();
    assert_eq!(o.str("a", true, &mut sink), Some("x"));
    assert_eq!(o.num("a", true, &mut sink), None);
    assert_eq!(o.non_negative("n", true, 1.0, &mut sink), None);
    assert_eq!(o.whole("c", true, 1, 10, &mut sink), None);
    assert_eq!(o.num("z", false, &mut sink), None);
    assert_eq!(o.num("z", true, &mut sink), None);
    assert_eq!(o.id("e", true, &mut sink), None);
    let got = sink.codes_and_paths();
    assert_eq!(
        got,
        [
            (code::WRONG_TYPE, "items[0].a"),
            (code::INVALID_VALUE, "items[0].n"),
            (code::INVALID_VALUE, "items[0].c"),
            (code::MISSING_FIELD, "items[0].z"),
            (code::INVALID_VALUE, "items[0].e"),
        ]
    );
}

#[test]
fn syntax_errors_give_line_and_column() {
    let mut sink = Sink::default();
    assert!(parse("{\n  \"a\": 1,\n  oops\n}", &mut sink).is_none());
    assert_eq!(sink.errors[0].code, code::NOT_JSON);
    assert!(
        sink.errors[0].reason.contains("line 3"),
        "{}",
        sink.errors[0].reason
    );
}

#[test]
fn numbers_beyond_their_bounds_are_out_of_range() {
    let v = json!({
        "t": 1e10, "tn": -1e10, "ok": -1e9, "d": 2e9, "s": 1e-7, "c": 1_000_001,
        "big": 18446744073709551616.0_f64, "odd": 9007199254740993_u64, "f": 1e3
    });
    let mut sink = Sink::default();
    let o = Obj::new(&v, "items[3]".into(), "an item", &mut sink).unwrap();
    assert_eq!(o.time("t", true, &mut sink), None);
    assert_eq!(o.time("tn", true, &mut sink), None);
    assert_eq!(o.time("ok", true, &mut sink), Some(-1e9));
    assert_eq!(o.non_negative("d", true, 1e9, &mut sink), None);
    assert_eq!(o.positive("s", true, 1e-6, 1e6, &mut sink), None);
    assert_eq!(o.whole("c", true, 1, 1_000_000, &mut sink), None);
    assert_eq!(o.whole("big", true, 0, 1 << 53, &mut sink), None);
    assert_eq!(o.whole("odd", true, 0, 1 << 53, &mut sink), None);
    assert_eq!(
        o.whole("odd", true, 0, u64::MAX, &mut sink),
        Some(9007199254740993)
    );
    assert_eq!(o.whole("f", true, 0, 1000, &mut sink), Some(1000));
    assert!(!o.count("t", 3, 2, "things", &mut sink));
    let got: Vec<_> = sink.errors.iter().map(|e| e.path.as_str()).collect();
    assert_eq!(
        got,
        [
            "items[3].t",
            "items[3].tn",
            "items[3].d",
            "items[3].s",
            "items[3].c",
            "items[3].big",
            "items[3].odd",
            "items[3].t"
        ]
    );
    assert!(sink.errors.iter().all(|e| e.code == code::OUT_OF_RANGE));
    let t = &sink.errors[0];
    assert!(
        t.reason.contains("1e10") && t.reason.contains("±1e9"),
        "{t:?}"
    );
    assert!(
        sink.errors[5].reason.contains("1.8446744073709552e19"),
        "{:?}",
        sink.errors[5]
    );
}

#[test]
fn numbers_beyond_f64_are_named_by_their_field() {
    let mut sink = Sink::default();
    let text = "{\n \"items\": [{ \"id\": \"é\", \"release\": 1e400 }],\n \"x\": -2E+999, \"y\": [1, 1e309] }";
    let v = parse(text, &mut sink).expect("parsed with stand-ins");
    let got = sink.codes_and_paths();
    assert_eq!(
        got,
        [
            (code::OUT_OF_RANGE, "items[0].release"),
            (code::OUT_OF_RANGE, "x"),
            (code::OUT_OF_RANGE, "y[1]")
        ]
    );
    assert!(sink.errors[0].reason.contains("1e400"));
    // Reading the stand-in as a number adds nothing: the field is already reported.
    let o = Obj::new(&v, String::new(), "a file", &mut sink).unwrap();
    assert_eq!(o.num("x", true, &mut sink), None);
    assert_eq!(sink.errors.len(), 3);
    // A real syntax error is still one.
    let mut sink = Sink::default();
    assert!(parse("{\"a\": 1e400 oops}", &mut sink).is_none());
    assert_eq!(sink.errors[0].code, code::NOT_JSON);
}
