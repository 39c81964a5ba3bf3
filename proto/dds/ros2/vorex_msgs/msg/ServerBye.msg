# vorex.wire.Bye from the server, on /vorex/server_bye.
string robot_name
uint8[16] participant_guid
uint32 seq  # this message's number among the server's to this robot (1, 2, ...)
string reason
