cairn_test(proto_test
  SOURCES ros_compat_test.cpp cdr_test.cpp json_codec_test.cpp reflect_test.cpp
  DEPS cairn::proto
  LABELS proto)
