# vorex.wire.Error, on /vorex/error. code: README.md, "Errors".
string robot_name
uint8[16] participant_guid
uint32 seq  # this message's number among the server's to this robot (1, 2, ...)
uint32 code
string message
