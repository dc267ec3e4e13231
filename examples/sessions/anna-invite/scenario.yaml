demonstrator: anna
behavior: invite
step: invite
functioning: focused
activity: idle
