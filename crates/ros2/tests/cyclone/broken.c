/* A peer that publishes samples the node cannot decode, under the ROS 2 type names the node
 * subscribes to (types from broken.idl): a "goal" that is not a string and a "goal picture"
 * that is not an image. The interop test runs it beside peer.c and checks
 * that the node counts them as malformed, logs them and goes on working.
 *
 * usage: broken DOMAIN SECONDS
 */
#include <dds/dds.h>
#include <stdio.h>
#include <stdlib.h>

#include "broken.h"

static dds_entity_t writer_on(dds_entity_t pp, const dds_topic_descriptor_t *desc,
                              const char *name) {
  dds_entity_t t = dds_create_topic(pp, desc, name, NULL, NULL);
  if (t < 0) {
    fprintf(stderr, "broken: topic %s: %s\n", name, dds_strretcode(-t));
    exit(2);
  }
  dds_qos_t *q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  dds_entity_t w = dds_create_writer(pp, t, q, NULL);
  dds_delete_qos(q);
  if (w < 0) {
    fprintf(stderr, "broken: writer %s: %s\n", name, dds_strretcode(-w));
    exit(2);
  }
  return w;
}

int main(int argc, char **argv) {
  if (argc != 3) {
    fprintf(stderr, "usage: broken DOMAIN SECONDS\n");
    return 2;
  }
  const dds_domainid_t domain = (dds_domainid_t)atoi(argv[1]);
  const int rounds = (int)(atof(argv[2]) * 2.0);
  dds_entity_t pp = dds_create_participant(domain, NULL, NULL);
  if (pp < 0) {
    fprintf(stderr, "broken: participant: %s\n", dds_strretcode(-pp));
    return 2;
  }
  dds_entity_t w_goal = writer_on(pp, &std_msgs_msg_dds__String__desc, "rt/openobject_nav/goal");
  dds_entity_t w_picture =
      writer_on(pp, &sensor_msgs_msg_dds__Image__desc, "rt/openobject_nav/goal_image");
  std_msgs_msg_dds__String_ goal = {.data = 1000000u};
  sensor_msgs_msg_dds__Image_ image = {.height = 48u};
  int sent = 0;
  for (int i = 0; i < rounds; i++) {
    if (dds_write(w_goal, &goal) == DDS_RETCODE_OK) sent++;
    if (dds_write(w_picture, &image) == DDS_RETCODE_OK) sent++;
    dds_sleepfor(DDS_MSECS(500));
  }
  printf("broken: sent %d undecodable samples\n", sent);
  dds_delete(pp);
  return 0;
}
