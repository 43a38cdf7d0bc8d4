# yaml-language-server: $schema=../thymio_fsm/lang/schema/machine.schema.json
# square_track that stops after a number of laps, given as a param: --set laps=3.
# A lap is four corners; the robot counts each entry into 'forward' (one at the start, then one
# after each corner), so it stops on the lane after its last corner.
extends: square_track.yaml
name: square_laps
description: square_track that stops after 'laps' laps (four corners each) on the lane after its last corner.
params:
  laps: {value: 3, min: 1, max: 1000}
vars:
  lanes: {value: 0, min: 0, max: 4001}   # entries into 'forward': the first lane, then one after each corner
always:
  - to: done
    when: lanes > 4 * laps
  # square_track's own 'always' row, restated: an 'extends' replaces a list
  - to: out_of_bounds
    when: left == floor and right == floor
    do: [snapshot floor_start]
    except: [look_around, seek, out_of_bounds, done]
states:
  forward:
    on_enter: [add lanes 1]
  done:
    description: The laps are done - stop.
    terminal: true
