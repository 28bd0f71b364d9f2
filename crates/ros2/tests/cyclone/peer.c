/* A ROS 2 peer on Eclipse Cyclone DDS (the C library, not ROS): what the interop test runs
 * against `openobject-nav ros2`. It publishes a robot's topics as rmw_cyclonedds does (DDS
 * topics `rt/...`, types `pkg::msg::dds_::Name_`): the occupancy grid on rt/map (reliable,
 * transient local), rt/tf_static and rt/tf (map -> base_link -> camera_color_optical_frame),
 * a 64 x 48 colour image (rgb8), its depth (16UC1, 2 m) and camera info (best effort, 5 Hz),
 * and, once the node's state says it has the map and has mapped a frame, a text goal on
 * rt/openobject_nav/goal. It listens for the node's markers, goal pose and state, and checks
 * each. It prints what it received and exits 0 when every check passed, 1 otherwise.
 *
 * usage: peer DOMAIN GOAL_TEXT MIN_X MIN_Y MAX_X MAX_Y TIMEOUT_S
 */
#include <dds/dds.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "ros2.h"

static double now_s(void) {
  struct timespec t;
  clock_gettime(CLOCK_REALTIME, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static builtin_interfaces_msg_dds__Time_ stamp_of(double t) {
  builtin_interfaces_msg_dds__Time_ s;
  s.sec = (int32_t)floor(t);
  s.nanosec = (uint32_t)((t - floor(t)) * 1e9);
  return s;
}

static dds_entity_t topic(dds_entity_t pp, const dds_topic_descriptor_t *desc, const char *name) {
  dds_entity_t t = dds_create_topic(pp, desc, name, NULL, NULL);
  if (t < 0) {
    fprintf(stderr, "peer: topic %s: %s\n", name, dds_strretcode(-t));
    exit(2);
  }
  return t;
}

static dds_qos_t *qos(int reliable, int latched, int depth) {
  dds_qos_t *q = dds_create_qos();
  dds_qset_reliability(q, reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT,
                       DDS_MSECS(100));
  dds_qset_durability(q, latched ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
  return q;
}

static dds_entity_t writer(dds_entity_t pp, dds_entity_t t, dds_qos_t *q) {
  dds_entity_t w = dds_create_writer(pp, t, q, NULL);
  dds_delete_qos(q);
  if (w < 0) {
    fprintf(stderr, "peer: writer: %s\n", dds_strretcode(-w));
    exit(2);
  }
  return w;
}

static dds_entity_t reader(dds_entity_t pp, dds_entity_t t, dds_qos_t *q) {
  dds_entity_t r = dds_create_reader(pp, t, q, NULL);
  dds_delete_qos(q);
  if (r < 0) {
    fprintf(stderr, "peer: reader: %s\n", dds_strretcode(-r));
    exit(2);
  }
  return r;
}

static geometry_msgs_msg_dds__TransformStamped_ transform(double t, const char *parent,
                                                          const char *child, double x,
                                                          double y, double z, double qx,
                                                          double qy, double qz, double qw) {
  geometry_msgs_msg_dds__TransformStamped_ m;
  memset(&m, 0, sizeof m);
  m.header.stamp = stamp_of(t);
  m.header.frame_id = (char *)parent;
  m.child_frame_id = (char *)child;
  m.transform.translation.x = x;
  m.transform.translation.y = y;
  m.transform.translation.z = z;
  m.transform.rotation.x = qx;
  m.transform.rotation.y = qy;
  m.transform.rotation.z = qz;
  m.transform.rotation.w = qw;
  return m;
}

/* A number after `"key":` in a JSON text, or -1. */
static long json_number(const char *json, const char *key) {
  char pat[64];
  snprintf(pat, sizeof pat, "\"%s\":", key);
  const char *p = strstr(json, pat);
  return p ? strtol(p + strlen(pat), NULL, 10) : -1;
}

int main(int argc, char **argv) {
  if (argc != 8) {
    fprintf(stderr, "usage: peer DOMAIN GOAL_TEXT MIN_X MIN_Y MAX_X MAX_Y TIMEOUT_S\n");
    return 2;
  }
  const dds_domainid_t domain = (dds_domainid_t)atoi(argv[1]);
  const char *goal_text = argv[2];
  const double lo_x = atof(argv[3]), lo_y = atof(argv[4]);
  const double hi_x = atof(argv[5]), hi_y = atof(argv[6]);
  const double timeout = atof(argv[7]);
  /* The robot stands in the middle of the house, facing +x. */
  const double rx = 0.5 * (lo_x + hi_x), ry = 0.5 * (lo_y + hi_y);

  dds_entity_t pp = dds_create_participant(domain, NULL, NULL);
  if (pp < 0) {
    fprintf(stderr, "peer: participant: %s\n", dds_strretcode(-pp));
    return 2;
  }
  dds_entity_t w_map = writer(
      pp, topic(pp, &nav_msgs_msg_dds__OccupancyGrid__desc, "rt/map"), qos(1, 1, 1));
  dds_entity_t w_tf_static = writer(
      pp, topic(pp, &tf2_msgs_msg_dds__TFMessage__desc, "rt/tf_static"), qos(1, 1, 1));
  dds_entity_t w_tf =
      writer(pp, topic(pp, &tf2_msgs_msg_dds__TFMessage__desc, "rt/tf"), qos(1, 0, 100));
  dds_entity_t w_rgb = writer(
      pp, topic(pp, &sensor_msgs_msg_dds__Image__desc, "rt/camera/color/image_raw"),
      qos(0, 0, 5));
  dds_entity_t w_depth = writer(
      pp,
      topic(pp, &sensor_msgs_msg_dds__Image__desc, "rt/camera/aligned_depth_to_color/image_raw"),
      qos(0, 0, 5));
  dds_entity_t w_info = writer(
      pp, topic(pp, &sensor_msgs_msg_dds__CameraInfo__desc, "rt/camera/color/camera_info"),
      qos(0, 0, 5));
  dds_entity_t w_goal = writer(
      pp, topic(pp, &std_msgs_msg_dds__String__desc, "rt/openobject_nav/goal"), qos(1, 0, 10));
  dds_entity_t r_pose = reader(
      pp, topic(pp, &geometry_msgs_msg_dds__PoseStamped__desc, "rt/goal_pose"), qos(1, 0, 10));
  dds_entity_t r_markers = reader(
      pp, topic(pp, &visualization_msgs_msg_dds__MarkerArray__desc, "rt/openobject_nav/graph"),
      qos(1, 1, 1));
  dds_entity_t r_state = reader(
      pp, topic(pp, &std_msgs_msg_dds__String__desc, "rt/openobject_nav/state"), qos(1, 1, 1));

  /* The map: free 10 cm cells over the house, a 1 m margin of occupied cells around. */
  const float res = 0.1f;
  const uint32_t gw = (uint32_t)ceil((hi_x - lo_x + 2.0) / res);
  const uint32_t gh = (uint32_t)ceil((hi_y - lo_y + 2.0) / res);
  nav_msgs_msg_dds__OccupancyGrid_ map;
  memset(&map, 0, sizeof map);
  map.header.stamp = stamp_of(now_s());
  map.header.frame_id = "map";
  map.info.resolution = res;
  map.info.width = gw;
  map.info.height = gh;
  map.info.origin.position.x = lo_x - 1.0;
  map.info.origin.position.y = lo_y - 1.0;
  map.info.origin.orientation.w = 1.0;
  map.data._length = map.data._maximum = gw * gh;
  map.data._buffer = calloc(gw * gh, 1);
  for (uint32_t j = 0; j < gh; j++)
    for (uint32_t i = 0; i < gw; i++)
      if (i < 5 || j < 5 || i + 5 >= gw || j + 5 >= gh) map.data._buffer[j * gw + i] = 100;
  map.data._release = false;

  /* base_link -> camera: 1 m up, optical axes (x right, y down, z forward) facing +x. */
  geometry_msgs_msg_dds__TransformStamped_ statics[1] = {transform(
      now_s(), "base_link", "camera_color_optical_frame", 0.0, 0.0, 1.0, -0.5, 0.5, -0.5, 0.5)};
  tf2_msgs_msg_dds__TFMessage_ tf_static;
  tf_static.transforms._length = tf_static.transforms._maximum = 1;
  tf_static.transforms._buffer = statics;
  tf_static.transforms._release = false;

  /* The camera: 64 x 48, a grey floor-coloured picture, a wall 2 m ahead. */
  enum { W = 64, H = 48 };
  static uint8_t rgb[W * H * 3];
  static uint8_t depth[W * H * 2];
  for (int p = 0; p < W * H; p++) {
    rgb[3 * p] = 120, rgb[3 * p + 1] = 110, rgb[3 * p + 2] = 100;
    depth[2 * p] = 2000 & 0xff, depth[2 * p + 1] = 2000 >> 8;
  }

  int sent_goal = 0, markers_ok = 0, pose_ok = 0, state_frames = 0, state_map = 0;
  long carriers = 0, labels = 0, total_markers = 0;
  double pose_x = 0, pose_y = 0;
  char first_label[128] = "";
  const double start = now_s();
  double next_tf = 0, next_image = 0, next_map = 0;
  while (now_s() - start < timeout) {
    const double t = now_s();
    if (t >= next_map) {
      /* Sent once and again every 5 s (latched: a late node gets it anyway). */
      map.header.stamp = stamp_of(t);
      dds_write(w_map, &map);
      statics[0].header.stamp = stamp_of(t);
      dds_write(w_tf_static, &tf_static);
      next_map = t + 5.0;
    }
    if (t >= next_tf) {
      geometry_msgs_msg_dds__TransformStamped_ base[1] = {
          transform(t, "map", "base_link", rx, ry, 0.0, 0.0, 0.0, 0.0, 1.0)};
      tf2_msgs_msg_dds__TFMessage_ tf;
      tf.transforms._length = tf.transforms._maximum = 1;
      tf.transforms._buffer = base;
      tf.transforms._release = false;
      dds_write(w_tf, &tf);
      next_tf = t + 0.05;
    }
    if (t >= next_image) {
      /* Stamped a little in the past, so tf has passed it when the node assembles. */
      const double ts = t - 0.1;
      sensor_msgs_msg_dds__CameraInfo_ info;
      memset(&info, 0, sizeof info);
      info.header.stamp = stamp_of(ts);
      info.header.frame_id = "camera_color_optical_frame";
      info.height = H;
      info.width = W;
      info.distortion_model = "plumb_bob";
      double k[9] = {50.0, 0.0, 32.0, 0.0, 50.0, 24.0, 0.0, 0.0, 1.0};
      memcpy(info.k, k, sizeof k);
      info.r[0] = info.r[4] = info.r[8] = 1.0;
      info.p[0] = 50.0, info.p[2] = 32.0, info.p[5] = 50.0, info.p[6] = 24.0, info.p[10] = 1.0;
      dds_write(w_info, &info);
      sensor_msgs_msg_dds__Image_ img;
      memset(&img, 0, sizeof img);
      img.header.stamp = stamp_of(ts);
      img.header.frame_id = "camera_color_optical_frame";
      img.height = H;
      img.width = W;
      img.encoding = "rgb8";
      img.step = W * 3;
      img.data._length = img.data._maximum = sizeof rgb;
      img.data._buffer = rgb;
      dds_write(w_rgb, &img);
      img.encoding = "16UC1";
      img.step = W * 2;
      img.data._length = img.data._maximum = sizeof depth;
      img.data._buffer = depth;
      dds_write(w_depth, &img);
      next_image = t + 0.2;
    }
    /* The node's state. */
    {
      void *samples[1] = {NULL};
      dds_sample_info_t si[1];
      while (dds_take(r_state, samples, si, 1, 1) > 0) {
        if (si[0].valid_data) {
          const std_msgs_msg_dds__String_ *s = samples[0];
          long frames = json_number(s->data, "frames");
          if (frames > state_frames) state_frames = (int)frames;
          if (strstr(s->data, "\"map_received\":true")) state_map = 1;
          if (!sent_goal && state_map && state_frames >= 1) {
            std_msgs_msg_dds__String_ goal = {(char *)goal_text};
            dds_write(w_goal, &goal);
            sent_goal = 1;
            printf("goal sent: %s (node state: %s)\n", goal_text, s->data);
            fflush(stdout);
          }
        }
        dds_return_loan(r_state, samples, 1);
        samples[0] = NULL;
      }
    }
    /* The node's markers. */
    {
      void *samples[1] = {NULL};
      dds_sample_info_t si[1];
      while (dds_take(r_markers, samples, si, 1, 1) > 0) {
        if (si[0].valid_data) {
          const visualization_msgs_msg_dds__MarkerArray_ *a = samples[0];
          long c = 0, l = 0;
          for (uint32_t i = 0; i < a->markers._length; i++) {
            const visualization_msgs_msg_dds__Marker_ *m = &a->markers._buffer[i];
            if (strcmp(m->ns, "carriers") == 0 && m->type == 1 && m->scale.x > 0 &&
                strcmp(m->header.frame_id, "map") == 0)
              c++;
            if (strcmp(m->ns, "carrier_labels") == 0 && m->type == 9 && m->text[0]) {
              if (!l) snprintf(first_label, sizeof first_label, "%s", m->text);
              l++;
            }
          }
          total_markers = a->markers._length;
          carriers = c;
          labels = l;
          if (c > 0 && l == c && a->markers._length > 0 && a->markers._buffer[0].action == 3)
            markers_ok = 1;
        }
        dds_return_loan(r_markers, samples, 1);
        samples[0] = NULL;
      }
    }
    /* The node's goal poses. */
    {
      void *samples[1] = {NULL};
      dds_sample_info_t si[1];
      while (dds_take(r_pose, samples, si, 1, 1) > 0) {
        if (si[0].valid_data) {
          const geometry_msgs_msg_dds__PoseStamped_ *p = samples[0];
          const geometry_msgs_msg_dds__Quaternion_ *q = &p->pose.orientation;
          double n = sqrt(q->x * q->x + q->y * q->y + q->z * q->z + q->w * q->w);
          int inside = p->pose.position.x >= lo_x - 1.0 && p->pose.position.x <= hi_x + 1.0 &&
                       p->pose.position.y >= lo_y - 1.0 && p->pose.position.y <= hi_y + 1.0;
          printf("goal pose: frame %s at (%.3f, %.3f, %.3f), |q| = %.6f\n", p->header.frame_id,
                 p->pose.position.x, p->pose.position.y, p->pose.position.z, n);
          fflush(stdout);
          if (strcmp(p->header.frame_id, "map") == 0 && fabs(n - 1.0) < 1e-6 && inside &&
              sent_goal) {
            pose_ok = 1;
            pose_x = p->pose.position.x;
            pose_y = p->pose.position.y;
          }
        }
        dds_return_loan(r_pose, samples, 1);
        samples[0] = NULL;
      }
    }
    if (markers_ok && pose_ok && state_frames >= 2) break;
    dds_sleepfor(DDS_MSECS(10));
  }
  printf("markers: %ld in the last array, %ld carrier boxes, %ld carrier labels (first: %s)\n",
         total_markers, carriers, labels, first_label);
  printf("state: frames mapped %d, map received %d; goal sent %d; goal pose (%.3f, %.3f)\n",
         state_frames, state_map, sent_goal, pose_x, pose_y);
  int ok = markers_ok && pose_ok && state_frames >= 2 && state_map;
  printf("%s\n", ok ? "interop: every check passed" : "interop: FAILED");
  free(map.data._buffer);
  dds_delete(pp);
  return ok ? 0 : 1;
}
