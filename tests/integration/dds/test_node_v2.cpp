// Test-only node of topic version 2: writes "tissuetrack/v2/ForceLevel" until killed or --duration.
#include <cstdio>
#include <cstdlib>
#include <string>

#include <dds/dds.h>

#include "tissuetrack_topics_v2.h"

int main(int argc, char** argv) {
  int domain = 0;
  double duration_s = 10.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--domain") domain = std::atoi(argv[i + 1]);
    else if (a == "--duration") duration_s = std::atof(argv[i + 1]);
  }
  const dds_entity_t pp = dds_create_participant(static_cast<dds_domainid_t>(domain), nullptr, nullptr);
  if (pp < 0) {
    std::fprintf(stderr, "tt_dds_test_node_v2: %s\n", dds_strretcode(pp));
    return 1;
  }
  const std::string name = "tissuetrack/v" + std::to_string(tissuetrack_v2_TOPICS_VERSION) + "/ForceLevel";
  const dds_entity_t tp = dds_create_topic(pp, &tissuetrack_v2_ForceLevel_desc, name.c_str(), nullptr, nullptr);
  const dds_entity_t wr = dds_create_writer(pp, tp, nullptr, nullptr);
  if (tp < 0 || wr < 0) {
    std::fprintf(stderr, "tt_dds_test_node_v2: cannot create the writer\n");
    return 1;
  }
  tissuetrack_v2_ForceLevel s{};
  const int n = static_cast<int>(duration_s * 50.0);
  for (int k = 0; k < n; ++k) {
    s.seq = static_cast<unsigned long long>(k);
    s.force_n = 1.0F;
    (void)dds_write(wr, &s);
    dds_sleepfor(DDS_MSECS(20));
  }
  dds_delete(pp);
  return 0;
}
