# Users and profiles of the teleop robot (seed §6.2.1). Only salted Argon2id hashes are
# stored; make one with:  echo 'PASSWORD' | rhr user hash
#
# Demo accounts (see README.md): demo / moonwalk (operator or observer),
# watcher / moonwalk (observer only).
profiles:
  operator: operator   # may take control and move the robot
  observer: observer   # may connect and query only
users:
  demo:
    hash: "$argon2id$v=19$m=65536,t=2,p=1$8k03YdEmtlnRQGxvdx3Tdg$QFovnBIzbzDQypAXNYF5u7KctE2jYs7ex5IhsVxopRI"
    profiles: [operator, observer]
  watcher:
    hash: "$argon2id$v=19$m=65536,t=2,p=1$8k03YdEmtlnRQGxvdx3Tdg$QFovnBIzbzDQypAXNYF5u7KctE2jYs7ex5IhsVxopRI"
    profiles: [observer]
