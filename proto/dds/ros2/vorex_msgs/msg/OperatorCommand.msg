# vorex.wire.OperatorCommand from an operator, on /vorex/command; answered on
# /vorex/command_answer. action: 1 PAUSE, 2 RESUME, 3 STOP, 4 RETURN_HOME, 5 RETIRE, 6 RESTORE,
# 7 SET_TARGET_COVERAGE.
string operator_token    # vorexd --operator-token; any from this machine when it has none
string client_name       # free text for the log
uint64 request_id        # echoed in the answer
uint32 action
string robot             # RETIRE, RESTORE: the robot's name or id
float64 target_coverage  # SET_TARGET_COVERAGE: in (0, 1]
