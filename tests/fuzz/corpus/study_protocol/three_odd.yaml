subjects: 3
conditions: [D, B]
trials_per_condition: 2
practice_laps: 1
