/* kairos-cyclone-peer: a foreign DDS peer of a Kairos run, written against
 * Cyclone DDS (a second DDS implementation) with its types generated from
 * idl/kairos.idl by Cyclone's idlc. It shares no code with Kairos.
 *
 * It records every sample of a run's kairos/plant/state/<i>,
 * kairos/agent/<i>/cmd, kairos/clock and kairos/leader/state topics as JSON
 * lines, and with --leader-x0 it *is* the run's leader: it follows the plant's
 * clock and publishes x0(k) on kairos/leader/state in place of kairos-leader,
 * integrating the forced oscillator of the scenario's `leader:` section with
 * the same classical RK4 step, operation for operation, as Kairos does.
 *
 * What it shows about interoperation (docs/interop.md): the partition
 * kairos.<run id>, the QoS of each topic (reliable; transient-local history
 * 64 on the streams; a writer's liveliness lease no longer than the 2 s that
 * Kairos's readers ask for), XCDR1 as the data representation, and type
 * names kairos::msg::<Type>. Exit status: 0 done, 1 failure (with a message
 * on stderr), 2 bad usage, 130 interrupted. */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <signal.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "dds/dds.h"
#include "kairos.h"

#define MAX_FOLLOWERS 64
#define MAX_STATE 16
#define BATCH 64

static volatile sig_atomic_t interrupted = 0;
static void on_signal(int sig) { (void)sig; interrupted = 1; }

static void die(const char *what, dds_return_t rc) {
  fprintf(stderr, "kairos-cyclone-peer: %s: %s\n", what, rc < 0 ? dds_strretcode(rc) : "failed");
  exit(1);
}

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---- the leader: x0' = f(t, x0), the scenario's forced_oscillator ---- */

struct leader {
  int n; /* 2m: positions then velocities */
  double x[MAX_STATE];
  double stiffness[MAX_STATE / 2], damping[MAX_STATE / 2], amplitude[MAX_STATE / 2], frequency[MAX_STATE / 2],
      phase[MAX_STATE / 2];
  double dt;
  long k;
};

/* v0l' = -stiffness_l p0l - damping_l v0l + amplitude_l cos(frequency_l t + phase_l) */
static void leader_f(const struct leader *s, double t, const double *x, double *f) {
  const int m = s->n / 2;
  for (int l = 0; l < m; ++l) f[l] = x[m + l];
  for (int l = 0; l < m; ++l)
    f[m + l] = -s->stiffness[l] * x[l] - s->damping[l] * x[m + l] + s->amplitude[l] * cos(s->frequency[l] * t + s->phase[l]);
}

/* One classical RK4 step from t_k = k dt, in Kairos's order of operations
 * (common/include/kairos/rk4.hpp), so that x0(k) is the same double. */
static void leader_step(struct leader *s) {
  const int n = s->n;
  const double t = (double)s->k * s->dt, h = s->dt, h2 = 0.5 * s->dt;
  double k1[MAX_STATE], k2[MAX_STATE], k3[MAX_STATE], k4[MAX_STATE], y[MAX_STATE];
  leader_f(s, t, s->x, k1);
  for (int j = 0; j < n; ++j) y[j] = s->x[j] + h2 * k1[j];
  leader_f(s, t + h2, y, k2);
  for (int j = 0; j < n; ++j) y[j] = s->x[j] + h2 * k2[j];
  leader_f(s, t + h2, y, k3);
  for (int j = 0; j < n; ++j) y[j] = s->x[j] + h * k3[j];
  leader_f(s, t + h, y, k4);
  for (int j = 0; j < n; ++j) s->x[j] = s->x[j] + (h / 6.0) * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
  ++s->k;
}

/* ---- command line ---- */

static int parse_list(const char *what, const char *text, double *out, int max) {
  int count = 0;
  const char *p = text;
  while (*p) {
    char *end;
    errno = 0;
    const double v = strtod(p, &end);
    if (end == p || errno != 0 || !isfinite(v) || count == max) {
      fprintf(stderr, "kairos-cyclone-peer: %s: '%s' is not a list of at most %d finite numbers\n", what, text, max);
      exit(2);
    }
    out[count++] = v;
    p = end;
    if (*p == ',') ++p;
    else if (*p) {
      fprintf(stderr, "kairos-cyclone-peer: %s: unexpected '%c' in '%s'\n", what, *p, text);
      exit(2);
    }
  }
  return count;
}

static long parse_long(const char *what, const char *text, long lo, long hi) {
  char *end;
  errno = 0;
  const long v = strtol(text, &end, 10);
  if (*text == '\0' || *end != '\0' || errno != 0 || v < lo || v > hi) {
    fprintf(stderr, "kairos-cyclone-peer: %s: '%s' is not an integer in [%ld, %ld]\n", what, text, lo, hi);
    exit(2);
  }
  return v;
}

static void usage(FILE *to) {
  fprintf(to,
          "kairos-cyclone-peer: a Cyclone DDS peer of a Kairos run (a second DDS implementation).\n"
          "Records every sample of kairos/plant/state/<i>, kairos/agent/<i>/cmd, kairos/clock and\n"
          "kairos/leader/state of run --run-id as JSON lines; with --leader-x0 it is the run's leader.\n"
          "Before the run can start it waits until every Kairos writer it reads is matched.\n\n"
          "  --domain D            DDS domain id (default 0)\n"
          "  --run-id R            the run id (partition kairos.R); required\n"
          "  --followers N         followers of the run; required\n"
          "  --record FILE         where the JSON lines go; required\n"
          "  --startup-timeout S   seconds for the run's writers to appear (default 30)\n"
          "  --step-timeout S      seconds without any sample before giving up (default 10)\n"
          "  --xcdr2               write XCDR2 instead of XCDR1 (Fast DDS 2.9 does not match it)\n"
          "  leader (all of these, or none):\n"
          "  --leader-x0 LIST      x0(0) = col(p0, v0), comma-separated\n"
          "  --leader-stiffness L  --leader-damping L  --leader-amplitude L\n"
          "  --leader-frequency L  --leader-phase L     one value per axis\n"
          "  --dt S                the sampling period Ts\n");
}

struct options {
  int domain;
  unsigned long long run_id;
  int followers;
  const char *record;
  double startup_timeout, step_timeout;
  bool xcdr2;
  bool lead;
  struct leader leader;
};

static void parse(int argc, char **argv, struct options *o) {
  enum { DOMAIN = 1, RUN_ID, FOLLOWERS, RECORD, STARTUP, STEP, XCDR2, X0, STIFF, DAMP, AMP, FREQ, PHASE, DT, HELP };
  static const struct option long_options[] = {
      {"domain", required_argument, 0, DOMAIN},        {"run-id", required_argument, 0, RUN_ID},
      {"followers", required_argument, 0, FOLLOWERS},  {"record", required_argument, 0, RECORD},
      {"startup-timeout", required_argument, 0, STARTUP}, {"step-timeout", required_argument, 0, STEP},
      {"xcdr2", no_argument, 0, XCDR2},                {"leader-x0", required_argument, 0, X0},
      {"leader-stiffness", required_argument, 0, STIFF}, {"leader-damping", required_argument, 0, DAMP},
      {"leader-amplitude", required_argument, 0, AMP}, {"leader-frequency", required_argument, 0, FREQ},
      {"leader-phase", required_argument, 0, PHASE},   {"dt", required_argument, 0, DT},
      {"help", no_argument, 0, HELP},                  {0, 0, 0, 0}};
  memset(o, 0, sizeof *o);
  o->startup_timeout = 30;
  o->step_timeout = 10;
  int counts[6] = {-1, -1, -1, -1, -1, -1};
  double dt = 0;
  int c;
  while ((c = getopt_long(argc, argv, "h", long_options, NULL)) != -1) {
    struct leader *s = &o->leader;
    switch (c) {
      case DOMAIN: o->domain = (int)parse_long("--domain", optarg, 0, 232); break;
      case RUN_ID: {
        char *end;
        errno = 0;
        o->run_id = strtoull(optarg, &end, 10);
        if (*optarg == '\0' || *end != '\0' || errno != 0 || o->run_id == 0) {
          fprintf(stderr, "kairos-cyclone-peer: --run-id: '%s' is not a positive integer\n", optarg);
          exit(2);
        }
        break;
      }
      case FOLLOWERS: o->followers = (int)parse_long("--followers", optarg, 1, MAX_FOLLOWERS); break;
      case RECORD: o->record = optarg; break;
      case STARTUP: o->startup_timeout = (double)parse_long("--startup-timeout", optarg, 1, 3600); break;
      case STEP: o->step_timeout = (double)parse_long("--step-timeout", optarg, 1, 3600); break;
      case XCDR2: o->xcdr2 = true; break;
      case X0: counts[0] = parse_list("--leader-x0", optarg, s->x, MAX_STATE); break;
      case STIFF: counts[1] = parse_list("--leader-stiffness", optarg, s->stiffness, MAX_STATE / 2); break;
      case DAMP: counts[2] = parse_list("--leader-damping", optarg, s->damping, MAX_STATE / 2); break;
      case AMP: counts[3] = parse_list("--leader-amplitude", optarg, s->amplitude, MAX_STATE / 2); break;
      case FREQ: counts[4] = parse_list("--leader-frequency", optarg, s->frequency, MAX_STATE / 2); break;
      case PHASE: counts[5] = parse_list("--leader-phase", optarg, s->phase, MAX_STATE / 2); break;
      case DT: {
        char *end;
        dt = strtod(optarg, &end);
        if (*end != '\0' || !(dt > 0) || !isfinite(dt)) {
          fprintf(stderr, "kairos-cyclone-peer: --dt: '%s' is not a positive number\n", optarg);
          exit(2);
        }
        break;
      }
      case HELP:
      case 'h': usage(stdout); exit(0);
      default: usage(stderr); exit(2);
    }
  }
  if (optind != argc || o->run_id == 0 || o->followers == 0 || o->record == NULL) {
    fprintf(stderr, "kairos-cyclone-peer: --run-id, --followers and --record are required (and nothing else)\n");
    usage(stderr);
    exit(2);
  }
  int given = 0;
  for (int j = 0; j < 6; ++j) given += counts[j] >= 0;
  if (given == 0 && dt == 0) return;
  const int m = counts[0] / 2;
  if (given != 6 || dt == 0 || counts[0] < 2 || counts[0] % 2 != 0) {
    fprintf(stderr, "kairos-cyclone-peer: a leader needs --leader-x0 (an even count), --leader-stiffness, -damping, "
                    "-amplitude, -frequency, -phase and --dt\n");
    exit(2);
  }
  for (int j = 1; j < 6; ++j)
    if (counts[j] != m) {
      fprintf(stderr, "kairos-cyclone-peer: every --leader-* list needs %d value(s) (one per axis of x0)\n", m);
      exit(2);
    }
  o->lead = true;
  o->leader.n = counts[0];
  o->leader.dt = dt;
  o->leader.k = 0;
}

/* ---- recording ---- */

static void put_double(FILE *f, double v) {
  if (isnan(v)) fputs("NaN", f);
  else if (isinf(v)) fputs(v > 0 ? "Infinity" : "-Infinity", f);
  else fprintf(f, "%.17g", v);
}

static void put_seq(FILE *f, const char *name, const dds_sequence_double *s) {
  fprintf(f, ",\"%s\":[", name);
  for (uint32_t j = 0; j < s->_length; ++j) {
    if (j) fputc(',', f);
    put_double(f, s->_buffer[j]);
  }
  fputc(']', f);
}

static void put_stamp(FILE *f, const char *topic, int follower, const kairos_msg_StepStamp *st, double received) {
  fprintf(f, "{\"topic\":\"%s\",\"follower\":%d,\"step\":%lld,\"t\":", topic, follower, (long long)st->step);
  put_double(f, st->t);
  fprintf(f, ",\"received\":%.6f", received);
}

/* ---- DDS ---- */

static dds_qos_t *stream_qos(bool writer, bool xcdr2) {
  dds_qos_t *q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
  if (writer) {
    /* Kairos's readers ask for liveliness with a 2 s lease; a writer must offer
     * no longer a lease (Cyclone's default, infinite, would not match). */
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 64);
    dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC, DDS_SECS(2));
    dds_data_representation_id_t rep = xcdr2 ? DDS_DATA_REPRESENTATION_XCDR2 : DDS_DATA_REPRESENTATION_XCDR1;
    dds_qset_data_representation(q, 1, &rep);
  } else {
    dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0); /* a recorder loses nothing it was sent */
  }
  return q;
}

enum kind { STATE, COMMAND, CLOCK, LEADER };
struct input {
  dds_entity_t reader;
  enum kind kind;
  int follower;
  char topic[64];
};

static int matched_writers(dds_entity_t reader) {
  dds_subscription_matched_status_t st;
  const dds_return_t rc = dds_get_subscription_matched_status(reader, &st);
  if (rc < 0) die("subscription matched status", rc);
  return (int)st.current_count;
}

/* Why the plant and the pinned agents (which wait for the leader before they
 * make their command writers) did not take this leader's samples. */
static void explain_unmatched_leader(dds_entity_t writer) {
  dds_publication_matched_status_t matched;
  dds_offered_incompatible_qos_status_t incompatible;
  if (dds_get_publication_matched_status(writer, &matched) < 0 ||
      dds_get_offered_incompatible_qos_status(writer, &incompatible) < 0)
    return;
  if (incompatible.total_count > 0)
    fprintf(stderr, "kairos-cyclone-peer: %u Kairos reader(s) of kairos/leader/state refused this writer's QoS (policy id %d%s)\n",
            incompatible.total_count, (int)incompatible.last_policy_id,
            incompatible.last_policy_id == DDS_DATA_REPRESENTATION_QOS_POLICY_ID ? ", data representation: Fast DDS 2.9 reads XCDR1 only" : "");
  else if (matched.current_count == 0)
    fprintf(stderr, "kairos-cyclone-peer: no Kairos reader of kairos/leader/state matched this writer\n");
}

int main(int argc, char **argv) {
  struct options o;
  parse(argc, argv, &o);
  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);

  FILE *record = fopen(o.record, "w");
  if (!record) {
    fprintf(stderr, "kairos-cyclone-peer: cannot write %s: %s\n", o.record, strerror(errno));
    return 1;
  }
  char partition[64];
  snprintf(partition, sizeof partition, "kairos.%llu", o.run_id);

  /* Fast DDS 2.9 can miss the one directed SPDP answer Cyclone sends a new
   * participant (seen when it arrives within a millisecond of that
   * participant's first announcement); Cyclone's next spontaneous SPDP is 30 s
   * later by default, so that peer would not know this one until its own next
   * announcement, ~1 s on, and the samples of that second would be lost.
   * Announcing every 100 ms closes the gap (docs/interop.md). A user's own
   * CYCLONEDDS_URI is used as it is. */
  const char *uri = getenv("CYCLONEDDS_URI");
  if (uri == NULL || *uri == '\0') {
    const dds_entity_t domain =
        dds_create_domain((dds_domainid_t)o.domain, "<Discovery><SPDPInterval>100ms</SPDPInterval></Discovery>");
    if (domain < 0) die("create domain", domain);
  }
  /* Its participant name, which Fast DDS reads from SPDP: the plant's
   * start-up barrier awaits the clock's readers by name, so as the run's
   * leader it is "kairos-leader"; a listener is only an observer. */
  dds_qos_t *named = dds_create_qos();
  dds_qset_entity_name(named, o.lead ? "kairos-leader" : "kairos-cyclone-peer");
  const dds_entity_t pp = dds_create_participant((dds_domainid_t)o.domain, named, NULL);
  dds_delete_qos(named);
  if (pp < 0) die("create participant", pp);
  dds_qos_t *pq = dds_create_qos();
  dds_qset_partition1(pq, partition);
  const dds_entity_t sub = dds_create_subscriber(pp, pq, NULL), pub = dds_create_publisher(pp, pq, NULL);
  dds_delete_qos(pq);
  if (sub < 0) die("create subscriber", sub);
  if (pub < 0) die("create publisher", pub);

  /* The plant's clock waits for its readers, this one among them, so the run
   * cannot start before this process is ready: first the state and command
   * readers (and the leader writer, which the pinned agents wait for before
   * they make their command writers), then, once every one of those readers
   * has its writer, the clock reader. A listener (no --leader-x0) makes them
   * all at once. */
  struct input inputs[2 * MAX_FOLLOWERS + 2];
  int count = 0;
  dds_qos_t *rq = stream_qos(false, false);
  for (int i = 1; i <= o.followers; ++i)
    for (int kind = STATE; kind <= COMMAND; ++kind) {
      struct input *in = &inputs[count++];
      in->kind = (enum kind)kind;
      in->follower = i;
      snprintf(in->topic, sizeof in->topic, kind == STATE ? "kairos/plant/state/%d" : "kairos/agent/%d/cmd", i);
      const dds_entity_t tp = dds_create_topic(pp, kind == STATE ? &kairos_msg_State_desc : &kairos_msg_Command_desc,
                                               in->topic, NULL, NULL);
      if (tp < 0) die(in->topic, tp);
      in->reader = dds_create_reader(sub, tp, rq, NULL);
      if (in->reader < 0) die(in->topic, in->reader);
    }
  const dds_entity_t clock_topic = dds_create_topic(pp, &kairos_msg_Clock_desc, "kairos/clock", NULL, NULL);
  const dds_entity_t leader_topic =
      dds_create_topic(pp, &kairos_msg_LeaderState_desc, "kairos/leader/state", NULL, NULL);
  if (clock_topic < 0) die("kairos/clock", clock_topic);
  if (leader_topic < 0) die("kairos/leader/state", leader_topic);
  dds_entity_t leader_writer = 0;
  if (o.lead) {
    dds_qos_t *wq = stream_qos(true, o.xcdr2);
    leader_writer = dds_create_writer(pub, leader_topic, wq, NULL);
    dds_delete_qos(wq);
    if (leader_writer < 0) die("kairos/leader/state writer", leader_writer);
  } else {
    struct input *in = &inputs[count++];
    *in = (struct input){dds_create_reader(sub, leader_topic, rq, NULL), LEADER, 0, "kairos/leader/state"};
    if (in->reader < 0) die("kairos/leader/state reader", in->reader);
  }

  const double start = now_s();
  for (int ready = o.lead ? 0 : 1; ready < 2; ++ready) { /* a listener gates nothing: its clock reader at once */
    if (ready == 1) {
      struct input *in = &inputs[count++];
      *in = (struct input){dds_create_reader(sub, clock_topic, rq, NULL), CLOCK, 0, "kairos/clock"};
      if (in->reader < 0) die("kairos/clock reader", in->reader);
    }
    for (;;) {
      int missing = -1;
      for (int j = 0; j < count && missing < 0; ++j)
        if (matched_writers(inputs[j].reader) < 1) missing = j;
      if (missing < 0) break;
      if (interrupted) return 130;
      if (now_s() - start > o.startup_timeout) {
        fprintf(stderr, "kairos-cyclone-peer: no Kairos writer of %s in partition %s within %.0f s\n",
                inputs[missing].topic, partition, o.startup_timeout);
        if (o.lead) explain_unmatched_leader(leader_writer);
        return 1;
      }
      dds_sleepfor(DDS_MSECS(10));
    }
  }
  dds_delete_qos(rq);
  fprintf(stderr, "kairos-cyclone-peer: every writer matched after %.2f s\n", now_s() - start);

  const dds_entity_t ws = dds_create_waitset(pp);
  for (int j = 0; j < count; ++j) {
    const dds_entity_t rc = dds_create_readcondition(inputs[j].reader, DDS_ANY_STATE);
    if (rc < 0 || dds_waitset_attach(ws, rc, j) < 0) die("waitset", rc);
  }

  long samples = 0, published = 0;
  bool stopped = false;
  double last_sample = now_s(), stop_time = 0;
  void *buf[BATCH];
  dds_sample_info_t info[BATCH];
  while (!interrupted) {
    dds_waitset_wait(ws, NULL, 0, DDS_MSECS(100));
    for (int j = 0; j < count; ++j) {
      struct input *in = &inputs[j];
      for (;;) {
        memset(buf, 0, sizeof buf);
        const dds_return_t n = dds_take(in->reader, buf, info, BATCH, BATCH);
        if (n < 0) die(in->topic, n);
        if (n == 0) break;
        const double received = now_s() - start;
        for (int s = 0; s < n; ++s) {
          if (!info[s].valid_data) continue;
          if (in->kind == STATE) {
            const kairos_msg_State *m = buf[s];
            if (m->stamp.run_id != o.run_id) continue;
            put_stamp(record, "state", m->follower, &m->stamp, received);
            put_seq(record, "x", &m->x);
          } else if (in->kind == COMMAND) {
            const kairos_msg_Command *m = buf[s];
            if (m->stamp.run_id != o.run_id) continue;
            put_stamp(record, "cmd", m->follower, &m->stamp, received);
            put_seq(record, "u", &m->u);
            put_seq(record, "chi", &m->chi);
            put_seq(record, "weights", &m->weights);
            fputs(",\"residual\":", record);
            put_double(record, m->residual);
            fputs(",\"sigma_min\":", record);
            put_double(record, m->sigma_min);
            fprintf(record, ",\"saturated\":%s", m->saturated ? "true" : "false");
          } else if (in->kind == LEADER) {
            const kairos_msg_LeaderState *m = buf[s];
            if (m->stamp.run_id != o.run_id) continue;
            put_stamp(record, "leader", 0, &m->stamp, received);
            put_seq(record, "x", &m->x);
          } else {
            const kairos_msg_Clock *m = buf[s];
            if (m->stamp.run_id != o.run_id) continue;
            put_stamp(record, "clock", 0, &m->stamp, received);
            fprintf(record, ",\"action\":\"%s\",\"steps\":%lld", m->action == kairos_msg_CLOCK_STOP ? "stop" : "step",
                    (long long)m->steps);
            if (m->action == kairos_msg_CLOCK_STOP) {
              if (!stopped) stop_time = now_s();
              stopped = true;
            } else if (o.lead) {
              /* x0(k) on tick k; a repeated tick publishes the same state again */
              while (o.leader.k < m->stamp.step) leader_step(&o.leader);
              kairos_msg_LeaderState out;
              memset(&out, 0, sizeof out);
              out.stamp = (kairos_msg_StepStamp){o.run_id, m->stamp.step, (double)m->stamp.step * o.leader.dt};
              out.x._length = out.x._maximum = (uint32_t)o.leader.n;
              out.x._buffer = o.leader.x;
              out.x._release = false;
              const dds_return_t rc = dds_write(leader_writer, &out);
              if (rc < 0) die("write kairos/leader/state", rc);
              ++published;
            }
          }
          fputs("}\n", record);
          ++samples;
        }
        dds_return_loan(in->reader, buf, n);
        last_sample = now_s();
      }
    }
    if (stopped) {
      /* After the stop: keep what is still coming until the run's writers are gone. */
      int left = 0;
      for (int j = 0; j < count; ++j) left += matched_writers(inputs[j].reader);
      if (left == 0 || now_s() - stop_time > o.step_timeout) break;
    } else if (now_s() - last_sample > (samples ? o.step_timeout : o.startup_timeout)) {
      fprintf(stderr, "kairos-cyclone-peer: no sample of run %llu for %.0f s\n", o.run_id, now_s() - last_sample);
      fclose(record);
      dds_delete(pp);
      return 1;
    }
  }
  if (o.lead) {
    const dds_return_t rc = dds_wait_for_acks(leader_writer, DDS_SECS(5));
    if (rc < 0) fprintf(stderr, "kairos-cyclone-peer: leader samples not all acknowledged: %s\n", dds_strretcode(rc));
  }
  fclose(record);
  dds_delete(pp);
  fprintf(stderr, "kairos-cyclone-peer: %ld samples recorded, %ld leader states published%s\n", samples, published,
          interrupted ? " (interrupted)" : "");
  return interrupted ? 130 : 0;
}
