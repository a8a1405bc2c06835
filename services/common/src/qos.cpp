#include "cairn/mesh/qos.hpp"

namespace cairn::mesh {

const char* ToString(QosProfile profile) {
  switch (profile) {
    case QosProfile::kSensorStream: return "sensor-stream";
    case QosProfile::kReliableState: return "reliable-state";
    case QosProfile::kBulk: return "bulk";
    case QosProfile::kEvent: return "event";
  }
  return "?";
}

Qos::Qos(QosProfile profile, bool writer, std::uint32_t xcdr_version) : qos_(dds_create_qos()) {
  dds_qset_reliability(qos_, DDS_RELIABILITY_RELIABLE, DDS_SECS(2));
  switch (profile) {
    case QosProfile::kSensorStream:
      dds_qset_history(qos_, DDS_HISTORY_KEEP_LAST, 4);
      dds_qset_durability(qos_, DDS_DURABILITY_VOLATILE);
      break;
    case QosProfile::kReliableState:
      dds_qset_history(qos_, DDS_HISTORY_KEEP_LAST, 1);
      dds_qset_durability(qos_, DDS_DURABILITY_TRANSIENT_LOCAL);
      break;
    case QosProfile::kBulk:
      // Keep-all with a bounded queue: a writer that is 16 samples ahead of its slowest reader
      // blocks (flow control) instead of dropping what was not acknowledged yet.
      dds_qset_history(qos_, DDS_HISTORY_KEEP_ALL, 0);
      dds_qset_resource_limits(qos_, 16, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
      dds_qset_reliability(qos_, DDS_RELIABILITY_RELIABLE, DDS_SECS(5));
      dds_qset_durability(qos_, DDS_DURABILITY_VOLATILE);
      break;
    case QosProfile::kEvent:
      dds_qset_history(qos_, DDS_HISTORY_KEEP_ALL, 0);
      dds_qset_durability(qos_, DDS_DURABILITY_VOLATILE);
      break;
  }
  if (writer) {
    // Writers use the lowest representation the type allows; readers accept both, as ROS 2 does.
    const dds_data_representation_id_t rep =
        xcdr_version >= 2 ? DDS_DATA_REPRESENTATION_XCDR2 : DDS_DATA_REPRESENTATION_XCDR1;
    dds_qset_data_representation(qos_, 1, &rep);
    // An instance whose writer goes away is disposed, so late joiners do not see it as alive.
    dds_qset_writer_data_lifecycle(qos_, true);
  } else {
    const dds_data_representation_id_t reps[] = {DDS_DATA_REPRESENTATION_XCDR1, DDS_DATA_REPRESENTATION_XCDR2};
    dds_qset_data_representation(qos_, xcdr_version >= 2 ? 1 : 2, xcdr_version >= 2 ? &reps[1] : reps);
  }
}

Qos Qos::ReaderFor(bool reliable, bool transient_local, std::int32_t depth, std::uint32_t xcdr_version) {
  Qos q;
  dds_qset_reliability(q.qos_, reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT, DDS_SECS(1));
  dds_qset_durability(q.qos_, transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  dds_qset_history(q.qos_, DDS_HISTORY_KEEP_LAST, depth);
  const dds_data_representation_id_t reps[] = {DDS_DATA_REPRESENTATION_XCDR1, DDS_DATA_REPRESENTATION_XCDR2};
  dds_qset_data_representation(q.qos_, xcdr_version >= 2 ? 1 : 2, xcdr_version >= 2 ? &reps[1] : reps);
  return q;
}

}  // namespace cairn::mesh
