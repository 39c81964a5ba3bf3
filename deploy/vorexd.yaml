# vorexd configuration. Every key is optional; the value shown is the default. Flags given on
# the command line override what is here (vorexd --help lists them).

# TCP address to serve robots on, HOST:PORT. Port 0 picks a free port (vorexd prints the one
# it bound as "listening tcp://HOST:PORT"). 0.0.0.0 serves every interface: then set a token
# (without one vorexd warns at start, and still admits only clients on this machine).
listen: 127.0.0.1:7411

# The SQLite database: runs, episodes, robots, decisions, metrics, map snapshots, checkpoints
# (storage/SCHEMA.md). Relative paths are relative to the working directory; the systemd unit
# runs in /var/lib/vorex.
db: vorex.db

storage:
  # How long a database write waits for another process's lock [ms] before it fails, 0 to
  # 600000. Short, so a locked database never stalls the server's one thread: a goal whose
  # decision cannot be stored is not sent; the robot gets STORAGE_UNAVAILABLE, stays connected
  # and gets that same goal when it asks again and the write succeeds.
  busy_timeout_ms: 250
  # full: every commit (each decision before its Goal is sent) is fsync'ed before it returns,
  # so an answered goal survives a power cut or kernel crash, not only a crash of vorexd
  # (SQLite synchronous=FULL; README "Operating a running fleet" has its cost per decision).
  # normal: synced at checkpoints only, cheaper; a power cut may lose the last decisions.
  synchronous: full
  # Retention, applied once at start before the new run is created (the same as
  # `vorex runs prune --keep N --older-than DAYS`): keep the newest keep_runs ended runs and
  # those that ended less than max_age_days days ago; a run either limit keeps is kept, a
  # running run is never deleted. Unset: keep everything. vacuum: true rewrites the file
  # afterwards to give the freed space back (needs its size in free disk).
  # keep_runs: 100
  # max_age_days: 30
  vacuum: false
  # [s] One stored pose per robot per this much of its stamps (table poses, for
  # `vorex export`); 0: every observation.
  pose_interval_s: 0.2
  # Also store every scan (table scans; about 160 kB per robot-minute, README "MCAP export").
  record_scans: false
  # Checkpoint the open episode (table episode_checkpoints) so that a vorexd restarted after a
  # crash, a kill -9 or a power cut resumes it: its state with every decision round, its merged
  # map every checkpoint_map_every_rounds rounds. See resume_grace_s.
  checkpoint: true
  # Every round by default: the resumed map is the one of the last round. On a large map with
  # rounds many times a second (a simulated fleet), every 10 saves most of the cost (README,
  # "The daemon resumes after a restart").
  checkpoint_map_every_rounds: 1

# [s] At start, resume the episode an earlier vorexd left open (with a checkpoint): its robots
# have this long to reconnect with their names. 0: mark it interrupted instead.
resume_grace_s: 60

# The strategy choosing every goal: nearest, cost, utility, rrt, voronoi, joint (the round
# planned for the fleet together; fleets of up to 8 search), or a learned one (vrptr, which
# searches its rounds as joint does; vrptr:search=0 for its argmax alone; vrmatd3, rmatd3,
# matd3, mappo) when this build has them.
strategy: cost

# A learned strategy's checkpoint file; empty: the one shipped for that strategy.
policy: ""

# The fleet's shared secret; a robot presents it in its Hello. Empty: only clients on this
# machine (loopback) are admitted.
token: ""

# The operators' secret (`vorex ctl --token`, OperatorHello.operator_token; --operator-token).
# Empty: only operators on this machine (loopback) are admitted.
operator_token: ""

# The strategy's seed for an episode whose fleet states none (Hello.episode_seed = 0).
seed: 0

# sync: a decision round starts once every robot of the episode has asked (the paper's steps;
# a simulated fleet then gets exactly `vorex sim`'s decisions). async: each request is
# answered at once.
schedule: sync

# The time budget of one decision round [ms], 0 to 3600000 (flag --decision-budget-ms). The
# strategy checks it between robots (and between candidates where it can) and answers its best
# so far when it has passed; a robot it left undecided gets a Goal without target, reason
# out_of_time, and asks again. Each round that ran out is logged (warn) and counted in the
# end-of-run log line. 0: no budget, the default, so that decisions never depend on the
# machine's speed (a simulated fleet then gets exactly `vorex sim`'s decisions); 200 is a
# sensible budget for a real fleet.
decision_budget_ms: 0

# End every episode with the robots sent home (flag --return-home): once a decision round has
# no target for any robot (done at the target coverage below, or no reachable frontier left),
# each robot's next goal is its start pose (a stored decision), then a Goal without target,
# reason returned_home (say Bye). The episode is stored with the reason exploration ended.
return_home: false

# Every episode's target coverage, a known share of the merged map in (0, 1] (flag
# --target-coverage): once the merged map reaches it, every robot is answered done (reason
# done). Unset: none, the fleet ends its episodes. `vorex ctl target X` changes the open
# episode's.
# target_coverage: 0.9

# Robots without start poses (protocol version 2, README "Robots whose start poses nobody
# knows"): registrations after the first that must find the same match before the server takes
# it (flag --alignment-confirmations). More accept fewer wrong merges and align later.
alignment_confirmations: 1
# Scans of other robots that saw through where such a robot would stand (the robots see each
# other on their LiDAR) that refuse its match or undo its estimate (flag
# --alignment-witnesses); 0 turns the check off, for robots the others' LiDAR cannot see.
alignment_witnesses: 2

# Store a merged-map snapshot every this many rounds (and always at the end of an episode);
# 0: only at the end.
snapshot_every_steps: 0

# trace, debug, info, warn, error, off. The log goes to stderr, one line per event.
log_level: info

dds:
  # Serve ROS 2 robots over DDS too (proto/README.md has the topics and QoS).
  enabled: true
  # The DDS domain id (ROS_DOMAIN_ID), 0-232.
  domain: 0
  # A Cyclone DDS XML configuration file (or XML text); empty: Cyclone's default, which reads
  # CYCLONEDDS_URI. deploy/cyclonedds-loopback.xml keeps DDS on this machine.
  config: ""
  # true only when that configuration keeps DDS on this machine: DDS robots then count as
  # loopback clients, admitted without a token. Without it, a robot whose participant
  # announces only loopback addresses (its own loopback-only CYCLONEDDS_URI) is one anyway.
  loopback: false
  # Scan readers: reliable (matches the vorex link and ROS 2's default QoS) or, false, best
  # effort (also matches ROS 2 SensorDataQoS LiDAR drivers, at the price of lost scans; the
  # flag --dds-best-effort-scans). A best-effort scan publisher against reliable readers is
  # logged and its robot refused with BAD_VALUE naming the topic and the QoS.
  reliable_scans: true
  # DDS Security (README "Transport security"): an enclave directory of a `vorex keys`
  # keystore, e.g. /etc/vorex/keystore/enclaves/vorexd. Every vorex topic is then encrypted
  # and signed, and only participants with an enclave of the same keystore are matched, each
  # limited to its own robot's topics by its permissions. Empty: no DDS Security.
  enclave: ""

limits:
  # Robots in one episode; one more is refused with FLEET_FULL.
  max_robots: 64
  # Robot connections (welcomed by the server) open at once; one more is told FLEET_FULL.
  max_connections: 256
  # Connections that have not said Hello yet, 1 to 100000. They never take a robot's place:
  # when one more arrives, the one that has waited longest is closed (TIMEOUT).
  max_pending_connections: 64
  # The largest frame a robot may send [bytes] (a 720-beam observation is about 3 KiB). A
  # Hello whose LiDAR beam count would not fit an Observation in it is refused with BAD_VALUE
  # naming this limit (at 65536 bytes: at most 16361 beams).
  max_frame_bytes: 65536
  # Goal requests per robot and second, and the burst above that rate.
  max_goal_requests_per_s: 100
  goal_request_burst: 20
  # A robot silent this long [s] is dropped from the fleet; the others go on without it.
  silence_timeout_s: 30
  # A new connection has this long [s] to say Hello.
  hello_timeout_s: 10
  # sync schedule: the first round of an episode waits this long [s] at most for the first
  # robot's Hello.fleet_size robots, then starts with the robots present. (A fleet_size over
  # max_robots is refused with BAD_VALUE.)
  first_round_timeout_s: 30
  # Observations one robot may have queued while its round waits for the others [bytes] (a
  # 720-beam scan counts about 3 KiB), 65536 to 2^40; one more is answered QUEUE_FULL and the
  # robot is dropped from the fleet.
  max_queued_bytes_per_robot: 8388608
  # Failed authentication (BAD_TOKEN) from one peer address: after this many failures in a
  # row its Hellos are refused unchecked for auth_backoff_s [s], doubling with each further
  # failure up to auth_backoff_max_s [s]; a successful Hello forgets the peer.
  auth_failures_before_backoff: 3
  auth_backoff_s: 1
  auth_backoff_max_s: 60

# The merged map of an episode whose first robot proposes none (Hello.map_hint), and the most
# cells a proposed map may have.
map:
  resolution: 0.05    # [m/cell]
  origin: [-25, -25]  # [m], the outer corner of cell (0, 0) in "map"
  width: 1000         # [cells]
  height: 1000        # [cells]
  max_cells: 16000000
  # The range a Hello.map_hint resolution must lie in [m/cell]; outside it the Hello is
  # refused with BAD_VALUE. "resolution" above must lie in it too.
  min_resolution: 0.001
  max_resolution: 10

# TLS on the robots' TCP port (README "Transport security"; `vorex keys init` makes the files):
# with cert, key and ca set, clients speak TLS 1.3 (1.2 at least) to tls://HOST:PORT and must
# present a certificate the ca signed; a robot may register only the name its certificate
# carries (subject CN), and needs no token. Plaintext TCP is then admitted from loopback only
# (token rules as above) unless allow_plaintext. Flags --tls-cert, --tls-key, --tls-ca,
# --tls-allow-plaintext.
# tls:
#   cert: /etc/vorex/keystore/enclaves/vorexd/cert.pem
#   key: /etc/vorex/keystore/enclaves/vorexd/key.pem
#   ca: /etc/vorex/keystore/public/ca.cert.pem
#   allow_plaintext: false

# The live view (Foxglove WebSocket, README "Live view"): off unless this section (or
# --ws-listen) is given. Without a token it binds and admits loopback only.
# ws:
#   listen: 127.0.0.1:8765
#   token: SECRET                        # viewers connect to ws://HOST:PORT/?token=SECRET
#   max_viewers: 16
#   map_interval_s: 1.0                  # [s] at most one /map per this much wall time
#   max_queued_bytes: 33554432           # per viewer; older unsent messages are dropped
#   max_queued_per_subscription: 16
