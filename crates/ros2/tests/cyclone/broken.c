/* A peer that publishes samples the node cannot decode, under the ROS 2 type names the node
 * subscribes to (types from broken.idl): a "goal" that is not a string and a "goal picture"
 * that is not an image. It waits until the node's readers of both topics have matched its
 * writers, sends COUNT of each 0.1 s apart, waits for them to be acknowledged and exits.
 * The interop test runs it before peer.c, whose checks then show the node still works.
 *
 * usage: broken DOMAIN COUNT TIMEOUT_S
 * Exits 0 when every sample was sent and acknowledged, 1 when no reader matched in time.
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
  dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
  dds_entity_t w = dds_create_writer(pp, t, q, NULL);
  dds_delete_qos(q);
  if (w < 0) {
    fprintf(stderr, "broken: writer %s: %s\n", name, dds_strretcode(-w));
    exit(2);
  }
  return w;
}

static int matched(dds_entity_t w) {
  dds_publication_matched_status_t st;
  return dds_get_publication_matched_status(w, &st) == DDS_RETCODE_OK && st.current_count > 0;
}

int main(int argc, char **argv) {
  if (argc != 4) {
    fprintf(stderr, "usage: broken DOMAIN COUNT TIMEOUT_S\n");
    return 2;
  }
  const dds_domainid_t domain = (dds_domainid_t)atoi(argv[1]);
  const int count = atoi(argv[2]);
  const double timeout = atof(argv[3]);
  dds_entity_t pp = dds_create_participant(domain, NULL, NULL);
  if (pp < 0) {
    fprintf(stderr, "broken: participant: %s\n", dds_strretcode(-pp));
    return 2;
  }
  dds_entity_t w_goal = writer_on(pp, &std_msgs_msg_dds__String__desc, "rt/openobject_nav/goal");
  dds_entity_t w_picture =
      writer_on(pp, &sensor_msgs_msg_dds__Image__desc, "rt/openobject_nav/goal_image");
  double waited = 0.0;
  while (!(matched(w_goal) && matched(w_picture))) {
    if (waited >= timeout) {
      printf("broken: no reader of the goal topics matched in %.0f s\n", timeout);
      dds_delete(pp);
      return 1;
    }
    dds_sleepfor(DDS_MSECS(50));
    waited += 0.05;
  }
  std_msgs_msg_dds__String_ goal = {.data = 1000000u};
  sensor_msgs_msg_dds__Image_ image = {.height = 48u};
  int sent = 0;
  for (int i = 0; i < count; i++) {
    if (dds_write(w_goal, &goal) == DDS_RETCODE_OK) sent++;
    if (dds_write(w_picture, &image) == DDS_RETCODE_OK) sent++;
    dds_sleepfor(DDS_MSECS(100));
  }
  const int acked = dds_wait_for_acks(w_goal, DDS_SECS(5)) == DDS_RETCODE_OK &&
                    dds_wait_for_acks(w_picture, DDS_SECS(5)) == DDS_RETCODE_OK;
  printf("broken: sent %d undecodable samples (%s)\n", sent,
         acked ? "all acknowledged" : "NOT all acknowledged");
  dds_delete(pp);
  return sent == 2 * count && acked ? 0 : 1;
}
