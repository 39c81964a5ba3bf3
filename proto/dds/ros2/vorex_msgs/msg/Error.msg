# vorex.wire.Error, on /vorex/error. code: the values of vorex.wire.Error.Code.
string robot_name
uint8[16] participant_guid
uint32 seq
uint32 code
string message
