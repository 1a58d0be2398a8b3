# Open Job Description job template: usdies process, one task per shard of a stage list.
# Check it: openjd check job.yaml
# Run it on this machine: openjd run job.yaml -p StageList=stages.txt -p OutputFolder=out
# Submit it to AWS Deadline Cloud: deadline bundle submit (with this file as template.yaml)
specificationVersion: jobtemplate-2023-09
name: "usdies process {{RawParam.StageList}}"
description: >
  Bakes the photometric lights of every stage listed in StageList (one path a line, relative
  paths relative to the list's folder) into OutputFolder, in Shards tasks that may run at
  once on different workers. Each task writes a JSON report beside the outputs.
parameterDefinitions:
- name: StageList
  type: PATH
  objectType: FILE
  dataFlow: IN
  description: A text file listing the stages, one path a line (# starts a comment).
- name: OutputFolder
  type: PATH
  objectType: DIRECTORY
  dataFlow: OUT
  description: The output folder every task writes into.
- name: Shards
  type: INT
  default: $shards
  minValue: 1
  maxValue: 100000
  description: How many tasks the list is shared between.
- name: Target
  type: STRING
  default: $target
  allowedValues: [$targets]
  description: The renderers the UsdLux inputs are written for.
- name: UsdiesCommand
  type: STRING
  default: $command
  description: The usdies executable on the workers (a path, or a name on PATH).
steps:
- name: Process
  parameterSpace:
    taskParameterDefinitions:
    - name: Shard
      type: INT
      range: "1-{{Param.Shards}}"
  script:
    actions:
      onRun:
        command: "{{Param.UsdiesCommand}}"
        args:
        - process
        - --files-from
        - "{{Param.StageList}}"
        - -o
        - "{{Param.OutputFolder}}"
        - --shard
        - "{{Task.Param.Shard}}/{{Param.Shards}}"
        - --target
        - "{{Param.Target}}"
        - --quiet
        - --report
        - "{{Param.OutputFolder}}/usdies-report.shard{{Task.Param.Shard}}.json"
