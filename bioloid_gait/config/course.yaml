# The paper's trial: 1 m course, 1 m wide lane.
course_referee:
  ros__parameters:
    course_length: 1.0
    lane_width: 1.0
    time_limit: 60.0
