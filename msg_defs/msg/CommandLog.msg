# One ACT call with its request and its answer, as the node recorded it.
builtin_interfaces/Time stamp  # when the request arrived
string operation         # IDL name, e.g. movePTPJointAbs
string interface_type    # e.g. act_interface_msgs/srv/MovePTPJointAbs
string kind              # "service" or "action"
uint8[] request_cdr      # exact CDR of the request (action: the goal)
uint8[] response_cdr     # exact CDR of the response (action: the result)
string request_text      # the request, readable (YAML flow style)
string response_text     # the response, readable
ReturnId return_id
float64 duration_s       # from request to answer
