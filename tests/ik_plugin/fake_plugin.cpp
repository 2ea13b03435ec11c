// A plugin whose table declares FAKE_ABI_VERSION and whose chain has FAKE_JOINTS joints, for the
// loader's checks (a wrong ABI version, a joint count that differs from the chain's).
#include "armkit/ik/plugin.h"

struct armkit_ik_handle {
  int joints;
};

namespace {

armkit_ik_handle g_handle{FAKE_JOINTS};

armkit_ik_handle* create(const char*, const char*, const char*, const char*, char*, size_t) {
  return &g_handle;
}
int num_joints(const armkit_ik_handle* h) {
  return h->joints;
}
int solve(armkit_ik_handle*, const double*, const double*, const double*, double, double*) {
  return ARMKIT_IK_NO_SOLUTION;
}
void destroy(armkit_ik_handle*) {}

const armkit_ik_plugin kTable = {FAKE_ABI_VERSION, "fake", create, num_joints, solve, destroy};

}  // namespace

extern "C" const armkit_ik_plugin* armkit_ik_plugin_v1() {
  return &kTable;
}
