//! The configuration names of the crate's enums (configs/README.md lists them).

use rocktrack_contour::{
    BorderKind, ChainApprox, DegenerateRule, RetrievalMode, ShapeDistance, ShapeMetric,
};
use serde::{Serialize, de::DeserializeOwned};

#[track_caller]
fn name<T: Serialize + DeserializeOwned + PartialEq + std::fmt::Debug>(v: T, want: &str) {
    let json = serde_json::to_string(&v).unwrap();
    assert_eq!(json, want);
    assert_eq!(serde_json::from_str::<T>(&json).unwrap(), v);
}

#[test]
fn enum_names() {
    name(ShapeMetric::I1, "\"i1\"");
    name(ShapeMetric::I2, "\"i2\"");
    name(ShapeMetric::I3, "\"i3\"");
    name(DegenerateRule::OpenCv4, "\"open_cv4\"");
    name(DegenerateRule::OpenCv2, "\"open_cv2\"");
    assert_eq!(
        serde_json::from_str::<DegenerateRule>("\"opencv4\"").unwrap(),
        DegenerateRule::OpenCv4
    );
    assert_eq!(
        serde_json::from_str::<DegenerateRule>("\"opencv2\"").unwrap(),
        DegenerateRule::OpenCv2
    );
    name(RetrievalMode::External, "\"external\"");
    name(RetrievalMode::List, "\"list\"");
    name(RetrievalMode::CComp, "\"ccomp\"");
    name(RetrievalMode::Tree, "\"tree\"");
    name(ChainApprox::None, "\"none\"");
    name(ChainApprox::Simple, "\"simple\"");
    name(BorderKind::Outer, "\"outer\"");
    name(BorderKind::Hole, "\"hole\"");
    name(ShapeDistance::Value(0.5), "{\"value\":0.5}");
    name(ShapeDistance::Incomparable, "\"incomparable\"");
    assert!(serde_json::from_str::<ShapeMetric>("\"I4\"").is_err());
}
