description: jump-innsbruck ending at the touchdown (no landing phase), for comparison - what the landing changes in the distance and the touchdown posture
extends: jump-innsbruck
landing:
  phase: false
