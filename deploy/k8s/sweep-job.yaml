# A heliotwist sweep as a Kubernetes Indexed Job: pod i runs shard i+1 of 8 into a shared volume.
# The merge is a second Job run after this one completes (kubectl wait --for=condition=complete):
#   heliotwist sweep merge /results/shard-1 ... /results/shard-8 --out /results/merged
# Build an image with the heliotwist binary (cargo build --release; libopencv-dev's runtime libs),
# put the plan in the ConfigMap `heliotwist-plan`, and a ReadWriteMany claim `heliotwist-results`.
apiVersion: batch/v1
kind: Job
metadata:
  name: heliotwist-sweep
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: sweep
          image: heliotwist:latest
          resources:
            requests: { cpu: "2", memory: 2Gi }
          env:
            - name: SHARDS
              value: "8"
          command: ["/bin/sh", "-c"]
          args:
            - k=$((JOB_COMPLETION_INDEX + 1));
              exec heliotwist sweep --plan /plan/plan.toml --out /results/shard-$k
              --shard $k/$SHARDS --jobs 2
          volumeMounts:
            - { name: plan, mountPath: /plan, readOnly: true }
            - { name: results, mountPath: /results }
      volumes:
        - name: plan
          configMap: { name: heliotwist-plan }
        - name: results
          persistentVolumeClaim: { claimName: heliotwist-results }
