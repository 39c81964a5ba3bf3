# The answer to one OperatorCommand, on /vorex/command_answer: a CommandAck (error_code 0) or an
# Error (README.md, "Errors": 16 BAD_COMMAND, 4 BAD_TOKEN, ...).
uint8[16] participant_guid  # the commanding operator's participant
uint64 request_id
uint32 error_code           # 0: done
string message              # what was done, or the error naming the bad input
