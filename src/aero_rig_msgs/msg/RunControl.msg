# The rig supervisor's word to the nodes of one run (latched: transient local, depth 1).
# Published when the state changes and as a heartbeat (beat +1) every heartbeat period
# while the run lasts: a supervised node that hears no beat for its timeout stops.

uint8 STATE_ARMED=0      # nodes are up; nothing moves yet
uint8 STATE_RUN=1        # start (the plant publishes tick 0) and keep running
uint8 STATE_STOP=2       # the run is over (ended, tripped, aborted): stop ticking

std_msgs/Header header
uint32 run_id            # nodes with another run_id ignore this message
uint8 state
uint64 beat              # heartbeat counter
uint64 ticks_planned     # ticks the test plan has (0: not known yet)
string test              # one-line description of the test
string[] exited          # with STOP: the run's nodes that exited early (their readers never acknowledge)
