// SPDX-License-Identifier: Apache-2.0
// A Java agent that watches lcm-spy from inside its own JVM: prints its channel table and the last
// message it decoded per channel, double-clicks a channel to open lcm-spy's structure viewer, and
// keeps screenshots. Loaded with -javaagent (JAVA_TOOL_OPTIONS), so `edgetrack spy` runs unchanged.
//
// Agent arguments, comma-separated: OUT_DIR,TIMEOUT_S,MIN_MESSAGES,CHANNEL_TO_OPEN,CHANNEL...
// It waits until every CHANNEL has at least MIN_MESSAGES rows in lcm-spy's table (or TIMEOUT_S),
// then prints, one a line:
//   spy-row <channel> <type column> <num msgs> <undecodable>
//   spy-last <channel> <class> <field>=<value> ...
// and writes OUT_DIR/lcm-spy.png (the table) and OUT_DIR/lcm-spy-viewer.png (with the viewer).
// The JVM exits 0 when every CHANNEL appeared, 3 when one did not.
import java.awt.Frame;
import java.awt.Point;
import java.awt.Rectangle;
import java.awt.Robot;
import java.awt.Toolkit;
import java.awt.event.InputEvent;
import java.awt.image.BufferedImage;
import java.io.File;
import java.lang.reflect.Array;
import java.lang.reflect.Field;
import java.lang.reflect.Modifier;
import java.util.ArrayList;
import java.util.Arrays;
import java.util.List;
import java.util.concurrent.atomic.AtomicReference;
import javax.imageio.ImageIO;
import javax.swing.JFrame;
import javax.swing.JTable;
import javax.swing.SwingUtilities;
import javax.swing.table.TableModel;

public class SpyProbe {
  public static void premain(String agentArgs) {
    String[] a = agentArgs.split(",");
    Thread t = new Thread(() -> {
      int rc = 4;
      try {
        rc = probe(new File(a[0]), Integer.parseInt(a[1]), Integer.parseInt(a[2]), a[3],
            Arrays.asList(a).subList(4, a.length));
      } catch (Throwable e) {
        System.out.println("spy-probe error: " + e);
        e.printStackTrace(System.out);
      }
      System.out.flush();
      System.exit(rc);
    }, "spy-probe");
    t.setDaemon(true);
    t.start();
  }

  static JTable findTable(java.awt.Container c) {
    for (java.awt.Component child : c.getComponents()) {
      if (child instanceof JTable) return (JTable) child;
      if (child instanceof java.awt.Container) {
        JTable t = findTable((java.awt.Container) child);
        if (t != null) return t;
      }
    }
    return null;
  }

  static JFrame spyFrame() {
    for (Frame f : Frame.getFrames()) {
      if (f instanceof JFrame && "LCM Spy".equals(f.getTitle()) && f.isShowing()) return (JFrame) f;
    }
    return null;
  }

  // One row of the table as lcm-spy shows it: channel, type, num msgs, undecodable.
  static List<String[]> rows(JTable table) throws Exception {
    AtomicReference<List<String[]>> out = new AtomicReference<>();
    SwingUtilities.invokeAndWait(() -> {
      List<String[]> r = new ArrayList<>();
      TableModel m = table.getModel();
      for (int i = 0; i < m.getRowCount(); ++i) {
        r.add(new String[] {String.valueOf(m.getValueAt(i, 0)), String.valueOf(m.getValueAt(i, 1)),
            String.valueOf(m.getValueAt(i, 2)), String.valueOf(m.getValueAt(i, 7))});
      }
      out.set(r);
    });
    return out.get();
  }

  static Object field(Object o, String name) throws Exception {
    for (Class<?> c = o.getClass(); c != null; c = c.getSuperclass()) {
      try {
        Field f = c.getDeclaredField(name);
        f.setAccessible(true);
        return f.get(o);
      } catch (NoSuchFieldException e) {
        // keep looking in the superclass
      }
    }
    throw new NoSuchFieldException(name);
  }

  static String show(Object v) {
    if (v == null) return "null";
    if (v.getClass().isArray()) {
      StringBuilder s = new StringBuilder("[");
      int n = Math.min(Array.getLength(v), 4);
      for (int i = 0; i < n; ++i) s.append(i == 0 ? "" : ";").append(Array.get(v, i));
      return s.append(Array.getLength(v) > n ? ";...]" : "]").toString();
    }
    return String.valueOf(v);
  }

  // The objects lcm-spy itself decoded: its table model (a TableSorter around the Spy's
  // ChannelTableModel, an inner class) leads to the Spy and its ChannelData list.
  static void printLast(JTable table) throws Exception {
    Object sorter = table.getModel();
    Object inner = field(sorter, "tableModel");
    Object spy = field(inner, "this$0");
    @SuppressWarnings("unchecked")
    List<Object> channels = new ArrayList<>((List<Object>) field(spy, "channelList"));
    for (Object cd : channels) {
      Object last = field(cd, "last");
      StringBuilder s = new StringBuilder("spy-last " + field(cd, "name") + " ");
      s.append(last == null ? "null" : last.getClass().getName());
      if (last != null) {
        for (Field f : last.getClass().getFields()) {
          if (Modifier.isStatic(f.getModifiers())) continue;
          s.append(' ').append(f.getName()).append('=').append(show(f.get(last)));
        }
      }
      System.out.println(s);
    }
  }

  static void screenshot(Robot robot, File file) throws Exception {
    Rectangle screen = new Rectangle(Toolkit.getDefaultToolkit().getScreenSize());
    BufferedImage img = robot.createScreenCapture(screen);
    ImageIO.write(img, "png", file);
    System.out.println("spy-screenshot " + file);
  }

  static int probe(File outDir, int timeoutS, int minMessages, String open, List<String> want)
      throws Exception {
    long deadline = System.nanoTime() + timeoutS * 1_000_000_000L;
    JTable table = null;
    List<String[]> rows = new ArrayList<>();
    while (System.nanoTime() < deadline) {
      Thread.sleep(500);
      JFrame f = spyFrame();
      if (f == null) continue;
      if (table == null) table = findTable(f.getContentPane());
      if (table == null) continue;
      rows = rows(table);
      int seen = 0;
      for (String ch : want) {
        for (String[] r : rows) {
          if (r[0].equals(ch) && Long.parseLong(r[2].trim()) >= minMessages) ++seen;
        }
      }
      if (seen == want.size()) break;
    }
    if (table == null) {
      System.out.println("spy-probe: no lcm-spy window with a table appeared");
      return 3;
    }
    Thread.sleep(1500);  // one more refresh of the Hz column, for the screenshot
    rows = rows(table);
    boolean all = true;
    for (String ch : want) {
      boolean found = false;
      for (String[] r : rows) found |= r[0].equals(ch);
      all &= found;
    }
    for (String[] r : rows) System.out.println("spy-row " + String.join(" ", r));
    printLast(table);
    Robot robot = new Robot();
    screenshot(robot, new File(outDir, "lcm-spy.png"));

    // Open the structure viewer the way an operator does: a double click on the channel's row.
    final JTable t = table;
    AtomicReference<Point> at = new AtomicReference<>();
    SwingUtilities.invokeAndWait(() -> {
      for (int i = 0; i < t.getRowCount(); ++i) {
        if (open.equals(String.valueOf(t.getValueAt(i, 0)))) {
          Rectangle cell = t.getCellRect(i, 0, true);
          Point p = new Point(cell.x + cell.width / 2, cell.y + cell.height / 2);
          SwingUtilities.convertPointToScreen(p, t);
          at.set(p);
        }
      }
    });
    if (at.get() != null) {
      robot.mouseMove(at.get().x, at.get().y);
      for (int i = 0; i < 2; ++i) {
        robot.mousePress(InputEvent.BUTTON1_DOWN_MASK);
        robot.mouseRelease(InputEvent.BUTTON1_DOWN_MASK);
      }
      Thread.sleep(2500);
      for (Frame f : Frame.getFrames()) {
        if (f.isShowing()) System.out.println("spy-window " + f.getTitle());
      }
      screenshot(robot, new File(outDir, "lcm-spy-viewer.png"));
    }
    return all ? 0 : 3;
  }
}
