# ACT RETURN_ID: the answer of every operation.
# OK means the request was accepted (for a motion: queued), not that it has finished.
# Every non-OK answer carries a comment a person can act on.
int32 OK=0
int32 NG=-1
int32 STATUS_ERR=-2
int32 VALUE_ERR=-3
int32 NOT_SV_ON_ERR=-4
int32 FULL_MOTION_QUEUE_ERR=-5
int32 NOT_IMPLEMENTED=-6

int32 id
string comment
