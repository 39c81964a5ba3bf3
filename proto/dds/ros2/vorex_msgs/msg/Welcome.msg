# vorex.wire.Welcome, on /vorex/welcome, to robot_name and the robot's participant GUID.
string robot_name
uint8[16] participant_guid
uint32 seq  # this message's number among the server's to this robot (1, 2, ...)
uint32 robot_id
uint64 run_id
uint64 episode_id
uint32 protocol_version
MapGeometry merged_map
uint32 max_frame_bytes    # [bytes]
float64 silence_timeout_s  # [s]
string strategy
