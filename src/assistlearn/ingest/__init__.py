"""From recordings to demonstrations: audio to labeled utterances, skeleton tracks to robot arm angles."""
