# The loads on every track link at each integration step since the previous sample (the sub-steps
# of the interval, this instant last): what the stress node needs to integrate the links' modal
# equations at the simulation's own step. Published with the state messages of the same instant
# (same step and stamp). Per (sub-step, link) arrays are sub-step-major: entry s * len(link_id) + i
# is link link_id[i] at sub-step s (s = 0 .. n_steps - 1; sub-step n_steps - 1 is this instant).
# A sub-step is an integration step of dt, or, where the simulation redid a step at a contact event
# (vehicle.yaml simulation.event_substeps K > 1), one of that step's K sub-steps of dt / K.
# Floats are 32-bit (this stream carries n_steps times the state's size).
# Frames as in BodyStates and ContactForces (ground frame; px, py in the link frame).
std_msgs/Header header
uint64 step                   # integration step index of this instant (the last sub-step)
uint64 run_id                 # the run this message belongs to: track-twin up draws one per run and hands it to its nodes, whose subscribers use that run's messages only; 0 = not set (simulate, a node started alone)
uint32 n_steps                # sub-steps in this block
float64 dt                    # s, integration step
uint8[] divisions             # per sub-step: 1 = a step of dt, K = one of the K sub-steps of dt / K of a redone step (they come K in a row); empty = all 1
uint16[] link_id              # the chain's links in chain order (13, 14, ...)
float32[] theta               # rad, link angle, per (sub-step, link)
float32[] omega               # rad/s
float32[] ax                  # m/s^2, acceleration of the link's centre of mass, ground frame
float32[] ay                  # m/s^2
float32[] alpha               # rad/s^2
float32[] pin_fx              # N, force on the link at its front pin from the next link, ground frame
float32[] pin_fy              # N
float32[] pin_torque          # N m, moment on the link at its front pin from the next link (pin damping)
uint32[] contact_end          # per sub-step: number of contacts up to and including it (cumulative)
uint16[] contact_link_id      # per contact (all sub-steps in order): the link, as ContactForces link_id
uint16[] contact_partner_id   # as ContactForces partner_id
float32[] px                  # m, contact point, link frame
float32[] py                  # m
float32[] fx                  # N, force on the link, ground frame
float32[] fy                  # N
