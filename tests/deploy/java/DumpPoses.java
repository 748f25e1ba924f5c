// SPDX-License-Identifier: Apache-2.0
// Decodes an lcm-logger log with the generated Java classes (edgetrack-lcmtypes.jar) over lcm.jar.
//
// Prints every lcmt_pose as a CSV row with the columns `edgetrack log2csv` writes (the C++ side),
// so the test can compare the two field by field; counts lcmt_status and lcmt_truth messages and
// checks a few of their fields. Any message that fails to decode (a fingerprint or size mismatch
// between the Java and C++ types) is an error: exit 1.
// Usage: java -cp lcm.jar:edgetrack-lcmtypes.jar:. DumpPoses LOG POSE_CH STATUS_CH TRUTH_CH
import edgetrack.lcmt_pose;
import edgetrack.lcmt_status;
import edgetrack.lcmt_truth;
import java.io.EOFException;
import java.io.IOException;
import lcm.logging.Log;

public class DumpPoses {
  // The 21 upper-triangle entries of the 6x6 pose covariance, as edgetrack log2csv names them.
  static String covarianceHeader() {
    StringBuilder b = new StringBuilder();
    for (int i = 0; i < 6; i++) {
      for (int j = i; j < 6; j++) b.append(",cov_").append(i).append('_').append(j);
    }
    return b.toString();
  }

  public static void main(String[] args) throws IOException {
    Log log = new Log(args[0], "r");
    int poses = 0, statuses = 0, truths = 0, running = 0;
    System.out.println("log_utime,channel,sequence,exposure_utime,available_utime,publish_utime,"
        + "publish_wall_utime,camera_id,target_id,target_kind,x_m,y_m,z_m,qw,qx,qy,qz,"
        + "reprojection_error_px,corner_count,flags,processing_us,covariance_valid,ambiguity,tag_ids"
        + covarianceHeader());
    while (true) {
      Log.Event e;
      try {
        e = log.readNext();
      } catch (EOFException eof) {
        break;
      }
      if (e.channel.equals(args[1])) {
        lcmt_pose m = new lcmt_pose(e.data);
        poses++;
        StringBuilder b = new StringBuilder();
        b.append(e.utime).append(',').append(e.channel).append(',').append(m.sequence).append(',')
            .append(m.exposure_utime).append(',').append(m.available_utime).append(',')
            .append(m.publish_utime).append(',').append(m.publish_wall_utime).append(',')
            .append(m.camera_id).append(',').append(m.target_id).append(',')
            .append(m.target_kind);
        for (double v : m.position_m) b.append(',').append(v);
        for (double v : m.orientation_wxyz) b.append(',').append(v);
        b.append(',').append(m.reprojection_error_px).append(',').append(m.corner_count)
            .append(',').append(m.flags).append(',').append(m.processing_us).append(',')
            .append(m.covariance_valid ? 1 : 0).append(',').append(m.ambiguity).append(',');
        for (int k = 0; k < m.tag_count; k++) {
          if (k > 0) b.append(';');
          b.append(m.tag_ids[k]);
        }
        for (int i = 0; i < 6; i++) {
          for (int j = i; j < 6; j++) b.append(',').append(m.covariance[i * 6 + j]);
        }
        System.out.println(b);
      } else if (e.channel.equals(args[2])) {
        lcmt_status s = new lcmt_status(e.data);
        statuses++;
        if (s.state == lcmt_status.STATE_RUNNING) running++;
        if (s.num_targets < 0 || s.num_targets > lcmt_status.MAX_TARGETS) {
          System.err.println("status with num_targets " + s.num_targets);
          System.exit(1);
        }
        // The detection fields end the message: read wrongly, they would not be a share and counts.
        if (!(s.detection_cpu_share >= 0 && s.detection_cpu_share <= 64) || s.detections_run < 0
            || s.detections_skipped < 0) {
          System.err.println("status with detection share " + s.detection_cpu_share + ", run "
              + s.detections_run + ", skipped " + s.detections_skipped);
          System.exit(1);
        }
      } else if (e.channel.equals(args[3])) {
        lcmt_truth t = new lcmt_truth(e.data);
        truths++;
        double n = 0;
        for (double v : t.orientation_wxyz) n += v * v;
        if (Math.abs(n - 1.0) > 1e-9) {
          System.err.println("truth quaternion not unit: " + n);
          System.exit(1);
        }
      }
    }
    System.err.println("java: " + poses + " poses, " + statuses + " status (" + running
        + " RUNNING), " + truths + " truth");
  }
}
