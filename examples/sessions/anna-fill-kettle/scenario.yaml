demonstrator: anna
behavior: instruct_next_step
step: fill_kettle
functioning: focused
activity: completed
